#include "model/config.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "core/error.h"
#include "core/io.h"
#include "core/number_text.h"
#include "core/occ3d.h"
#include "core/yaml_util.h"

namespace occloop::model {
namespace {

void Check(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument("PreWorldConfig." + field + ": " + what);
}

std::string IntList(const std::vector<int>& v) {
  std::ostringstream s;
  s << "[";
  for (size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
  s << "]";
  return s.str();
}

// Reads `key` into *value when present (keeps the default otherwise).
template <class T>
void Opt(YamlMap& m, const std::string& key, T* value) {
  *value = m.Optional<T>(key, *value);
}
void OptList(YamlMap& m, const std::string& key, std::vector<int>* value) {
  if (m.Has(key)) *value = m.List<int>(key);
  else m.Optional<int>(key, 0);  // marks as read
}

// One reader per section of the config file: each reads its keys into the
// section's struct (keeping the defaults of absent optional keys) and fails
// on unknown keys (YamlMap::Finish).

void ReadBackbone(YamlMap b, BackboneConfig* c) {
  Opt(b, "stem_channels", &c->stem_channels);
  Opt(b, "stem_pool", &c->stem_pool);
  Opt(b, "block", &c->block);
  c->channels = b.List<int>("channels", true);
  c->blocks = b.List<int>("blocks", true);
  c->strides = b.List<int>("strides", true);
  Opt(b, "neck_channels", &c->neck_channels);
  b.Finish();
}

void ReadView(YamlMap& v, ViewTransformerConfig* c) {
  Opt(v, "depth_min_m", &c->depth_min_m);
  Opt(v, "depth_max_m", &c->depth_max_m);
  Opt(v, "depth_step_m", &c->depth_step_m);
  v.Finish();
}

void ReadVolume(YamlMap v, VolumeConfig* c) {
  c->nx = v.Required<int>("nx");
  c->ny = v.Required<int>("ny");
  c->nz = v.Required<int>("nz");
  c->channels = v.Required<int>("channels");
  v.Finish();
}

void ReadEncoder3d(YamlMap e, Encoder3dConfig* c) {
  c->channels = e.List<int>("channels", true);
  c->strides = e.List<int>("strides", true);
  Opt(e, "kind", &c->kind);
  OptList(e, "blocks", &c->blocks);
  Opt(e, "final_kernel", &c->final_kernel);
  e.Finish();
}

void ReadForecast(YamlMap& f, ForecastConfig* c) {
  Opt(f, "use_ego_state", &c->use_ego_state);
  Opt(f, "plan_hidden", &c->plan_hidden);
  f.Finish();
}

void ReadTrajectory(YamlMap& t, TrajectoryConfig* c) {
  OptList(t, "channels", &c->channels);
  t.Finish();
}

void ReadOccHead(YamlMap& h, OccHeadConfig* c) {
  Opt(h, "kernel", &c->kernel);
  Opt(h, "hidden1", &c->hidden1);
  Opt(h, "hidden2", &c->hidden2);
  Opt(h, "free_logit_margin", &c->free_logit_margin);
  h.Finish();
}

void ReadOutput(YamlMap& o, OutputConfig* c) {
  Opt(o, "nx", &c->nx);
  Opt(o, "ny", &c->ny);
  Opt(o, "nz", &c->nz);
  Opt(o, "fields_hidden", &c->fields_hidden);
  o.Finish();
}

/// @throws InputError naming file_label for a sampling other than trilinear or nearest.
void ReadRender(YamlMap& r, const std::string& file_label, RenderConfig* c) {
  Opt(r, "near_m", &c->near_m);
  Opt(r, "far_m", &c->far_m);
  Opt(r, "step_m", &c->step_m);
  Opt(r, "rays_per_step", &c->rays_per_step);
  Opt(r, "neighbor_frames", &c->neighbor_frames);
  Opt(r, "neighbor_weight", &c->neighbor_weight);
  Opt(r, "contraction_radius_m", &c->contraction_radius_m);
  Opt(r, "alpha_init", &c->alpha_init);
  Opt(r, "density_threshold", &c->density_threshold);
  std::string sampling = "trilinear";
  Opt(r, "sampling", &sampling);
  if (sampling == "nearest") {
    c->sampling = FieldSampling::kNearest;
  } else if (sampling != "trilinear") {
    throw InputError(file_label, "render.sampling", "expected trilinear or nearest, got '" + sampling + "'");
  }
  r.Finish();
}

void ReadLoss(YamlMap& l, LossConfig* c) {
  Opt(l, "silog", &c->silog);
  Opt(l, "semantic", &c->semantic);
  Opt(l, "rgb", &c->rgb);
  Opt(l, "distortion", &c->distortion);
  Opt(l, "entropy", &c->entropy);
  Opt(l, "lss_depth", &c->lss_depth);
  Opt(l, "silog_variance_focus", &c->silog_variance_focus);
  Opt(l, "focal", &c->focal);
  Opt(l, "lovasz", &c->lovasz);
  Opt(l, "sem_scal", &c->sem_scal);
  Opt(l, "geo_scal", &c->geo_scal);
  Opt(l, "trajectory", &c->trajectory);
  Opt(l, "focal_gamma", &c->focal_gamma);
  Opt(l, "focal_alpha", &c->focal_alpha);
  Opt(l, "focal_scale", &c->focal_scale);
  Opt(l, "focal_free_weight", &c->focal_free_weight);
  l.Finish();
}

void ReadTrain(YamlMap& t, TrainConfig* c) {
  Opt(t, "lr", &c->lr);
  Opt(t, "weight_decay", &c->weight_decay);
  Opt(t, "grad_clip", &c->grad_clip);
  Opt(t, "pretrain_epochs", &c->pretrain_epochs);
  Opt(t, "finetune_epochs", &c->finetune_epochs);
  Opt(t, "seed", &c->seed);
  Opt(t, "threads", &c->threads);
  Opt(t, "batch_size", &c->batch_size);
  Opt(t, "curriculum", &c->curriculum);
  t.Finish();
}

}  // namespace

int ViewTransformerConfig::num_bins() const {
  return static_cast<int>(std::lround((depth_max_m - depth_min_m) / depth_step_m));
}

bool PreWorldConfig::ChannelToHeight() const {
  return output.nx > 0 && (output.nx != volume.nx || output.nz != volume.nz);
}

void PreWorldConfig::Validate() const {
  Check(image_width >= 16 && image_height >= 16, "image_width/image_height",
        "expected >= 16, got " + std::to_string(image_width) + "x" + std::to_string(image_height));
  Check(num_cameras >= 1, "num_cameras", "expected >= 1, got " + std::to_string(num_cameras));
  Check(history_frames >= 0 && history_frames <= 4, "history_frames", "expected 0..4, got " + std::to_string(history_frames));
  const auto& b = backbone;
  Check(b.block == "basic" || b.block == "bottleneck", "backbone.block", "expected basic or bottleneck, got '" + b.block + "'");
  Check(b.channels.size() >= 2 && b.channels.size() == b.blocks.size() && b.channels.size() == b.strides.size(),
        "backbone", "channels, blocks and strides must have the same length >= 2, got " + IntList(b.channels) + " " +
                        IntList(b.blocks) + " " + IntList(b.strides));
  Check(b.strides.back() == 2, "backbone.strides", "the last stage must have stride 2 (the neck upsamples it by 2)");
  for (size_t i = 0; i < b.channels.size(); ++i) {
    Check(b.channels[i] > 0 && b.blocks[i] > 0 && (b.strides[i] == 1 || b.strides[i] == 2), "backbone",
          "stage " + std::to_string(i) + " needs channels > 0, blocks > 0, stride 1 or 2");
    if (b.block == "bottleneck") Check(b.channels[i] % 4 == 0, "backbone.channels", "bottleneck channels must be multiples of 4");
  }
  Check(b.stem_channels > 0 && b.neck_channels > 0, "backbone", "stem_channels and neck_channels must be > 0");
  int stride = 2 * (b.stem_pool ? 2 : 1);
  for (size_t i = 0; i + 1 < b.strides.size(); ++i) stride *= b.strides[i];
  Check(image_width % (2 * stride) == 0 && image_height % (2 * stride) == 0, "image_width/image_height",
        "must be multiples of " + std::to_string(2 * stride) + " (twice the feature stride)");
  Check(view.depth_min_m > 0 && view.depth_max_m > view.depth_min_m && view.depth_step_m > 0 && view.num_bins() >= 2,
        "view", "expected 0 < depth_min_m < depth_max_m and at least 2 bins");
  const OccGridSpec& g = Occ3dGrid();
  Check(volume.nx > 0 && g.nx % volume.nx == 0 && volume.ny > 0 && g.ny % volume.ny == 0 && volume.nz > 0 &&
            g.nz % volume.nz == 0,
        "volume", "nx, ny, nz must divide 200, 200, 16; got " + std::to_string(volume.nx) + "x" +
                      std::to_string(volume.ny) + "x" + std::to_string(volume.nz));
  Check(volume.nx * g.nz == volume.nz * g.nx && volume.ny == volume.nx, "volume",
        "voxels must be cubes: nx = ny and nz = nx * 16 / 200");
  Check(volume.channels > 0, "volume.channels", "expected > 0");
  Check(!encoder3d.channels.empty() && encoder3d.channels.size() == encoder3d.strides.size(), "encoder3d",
        "channels and strides must be non-empty lists of the same length");
  Check(encoder3d.final_kernel == 1 || encoder3d.final_kernel == 3, "encoder3d.final_kernel", "expected 1 or 3");
  Check(encoder3d.kind == "bev" || encoder3d.kind == "resnet3d", "encoder3d.kind",
        "expected bev or resnet3d, got '" + encoder3d.kind + "'");
  if (encoder3d.kind == "resnet3d") {
    Check(encoder3d.blocks.size() == encoder3d.channels.size(), "encoder3d.blocks",
          "resnet3d needs one block count per stage, got " + IntList(encoder3d.blocks));
    for (int b : encoder3d.blocks) Check(b >= 1, "encoder3d.blocks", "expected >= 1");
  } else {
    Check(encoder3d.blocks.empty(), "encoder3d.blocks", "only the resnet3d encoder takes blocks");
  }
  for (int s : encoder3d.strides) Check(s == 1 || s == 2, "encoder3d.strides", "expected 1 or 2");
  Check(forecast.plan_hidden > 0, "forecast.plan_hidden", "expected > 0");
  Check(trajectory.channels.size() == 3, "trajectory.channels", "expected three conv widths");
  Check(occ_head.kernel == 1 || occ_head.kernel == 3, "occ_head.kernel", "expected 1 or 3");
  Check(occ_head.hidden1 > 0 && occ_head.hidden2 > 0, "occ_head", "hidden1 and hidden2 must be > 0");
  Check(std::isfinite(occ_head.free_logit_margin), "occ_head.free_logit_margin", "expected a finite number");
  {
    const bool unset = output.nx == 0 && output.ny == 0 && output.nz == 0;
    const std::string got = std::to_string(output.nx) + "x" + std::to_string(output.ny) + "x" + std::to_string(output.nz);
    Check(unset || (output.nx > 0 && output.ny == output.nx && output.nz > 0 && g.nx % output.nx == 0 &&
                    g.nz % output.nz == 0 && output.nx % volume.nx == 0 && output.nz % volume.nz == 0),
          "output", "nx = ny and nz must divide 200 and 16 and be multiples of the volume's " +
                        std::to_string(volume.nx) + "x" + std::to_string(volume.ny) + "x" + std::to_string(volume.nz) +
                        " (or all 0: the volume's grid); got " + got);
    Check(output.fields_hidden > 0, "output.fields_hidden", "expected > 0");
  }
  Check(render.near_m > 0 && render.far_m > render.near_m && render.step_m > 0 && render.rays_per_step > 0 &&
            render.neighbor_frames >= 0 && render.neighbor_weight >= 0 && render.contraction_radius_m > 0,
        "render", "expected 0 < near_m < far_m, step_m > 0, rays_per_step > 0, neighbor_frames >= 0, "
                  "neighbor_weight >= 0, contraction_radius_m > 0");
  Check(render.alpha_init > 0 && render.alpha_init < 1, "render.alpha_init", "expected 0 < alpha_init < 1");
  Check(train.lr > 0 && train.weight_decay >= 0 && train.grad_clip > 0 && train.pretrain_epochs >= 0 &&
            train.finetune_epochs >= 0 && train.threads >= 1 && train.batch_size >= 1,
        "train", "expected lr > 0, weight_decay >= 0, grad_clip > 0, epochs >= 0, threads >= 1, batch_size >= 1");
  Check(train.curriculum == "authors" || train.curriculum == "stretched", "train.curriculum",
        "expected authors or stretched, got '" + train.curriculum + "'");
}

PreWorldConfig ParsePreWorldConfig(const std::string& yaml_text, const std::string& file_label) {
  YamlMap m = YamlMap::LoadString(yaml_text, file_label);
  PreWorldConfig c;
  c.name = m.Required<std::string>("name");
  c.image_width = m.Required<int>("image_width");
  c.image_height = m.Required<int>("image_height");
  Opt(m, "num_cameras", &c.num_cameras);
  Opt(m, "history_frames", &c.history_frames);
  ReadBackbone(m.Map("backbone"), &c.backbone);
  if (auto v = m.MaybeMap("view")) ReadView(*v, &c.view);
  ReadVolume(m.Map("volume"), &c.volume);
  ReadEncoder3d(m.Map("encoder3d"), &c.encoder3d);
  if (auto f = m.MaybeMap("forecast")) ReadForecast(*f, &c.forecast);
  if (auto t = m.MaybeMap("trajectory")) ReadTrajectory(*t, &c.trajectory);
  if (auto h = m.MaybeMap("occ_head")) ReadOccHead(*h, &c.occ_head);
  if (auto o = m.MaybeMap("output")) ReadOutput(*o, &c.output);
  if (auto r = m.MaybeMap("render")) ReadRender(*r, file_label, &c.render);
  if (auto l = m.MaybeMap("loss")) ReadLoss(*l, &c.loss);
  if (auto t = m.MaybeMap("train")) ReadTrain(*t, &c.train);
  m.Finish();
  try {
    c.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(file_label, "", e.what());
  }
  return c;
}

PreWorldConfig LoadPreWorldConfig(const std::string& path) {
  return ParsePreWorldConfig(ReadFileToString(path), path);
}

void SetInferenceSetting(PreWorldConfig* config, const std::string& key, const std::string& value) {
  auto number = [&](const char* expected) {
    const std::optional<double> v = ParseFiniteNumber(value);
    if (!v) throw InputError("--set", key, std::string("expected ") + expected + ", got '" + value + "'");
    return *v;
  };
  if (key == "occ_head.free_logit_margin") {
    config->occ_head.free_logit_margin = number("a finite number (logits)");
  } else if (key == "render.density_threshold") {
    config->render.density_threshold = number("a finite number");
  } else if (key == "train.threads") {
    const double v = number("an integer >= 1");
    if (v < 1 || v != std::floor(v) || v > 1024) throw InputError("--set", key, "expected an integer >= 1, got '" + value + "'");
    config->train.threads = static_cast<int>(v);
  } else {
    throw InputError("--set", key,
                     "not an inference setting (expected occ_head.free_logit_margin, render.density_threshold or "
                     "train.threads; the others shape the weights)");
  }
}

void CopyInferenceSettings(const PreWorldConfig& from, PreWorldConfig* to) {
  to->occ_head.free_logit_margin = from.occ_head.free_logit_margin;
  to->render.density_threshold = from.render.density_threshold;
  to->train.threads = from.train.threads;
}

std::string PreWorldConfigToYaml(const PreWorldConfig& c) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << c.name;
  e << YAML::Key << "image_width" << YAML::Value << c.image_width;
  e << YAML::Key << "image_height" << YAML::Value << c.image_height;
  e << YAML::Key << "num_cameras" << YAML::Value << c.num_cameras;
  e << YAML::Key << "history_frames" << YAML::Value << c.history_frames;
  e << YAML::Key << "backbone" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "stem_channels" << YAML::Value << c.backbone.stem_channels;
  e << YAML::Key << "stem_pool" << YAML::Value << c.backbone.stem_pool;
  e << YAML::Key << "block" << YAML::Value << c.backbone.block;
  e << YAML::Key << "channels" << YAML::Value << YAML::Flow << c.backbone.channels;
  e << YAML::Key << "blocks" << YAML::Value << YAML::Flow << c.backbone.blocks;
  e << YAML::Key << "strides" << YAML::Value << YAML::Flow << c.backbone.strides;
  e << YAML::Key << "neck_channels" << YAML::Value << c.backbone.neck_channels;
  e << YAML::EndMap;
  e << YAML::Key << "view" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "depth_min_m" << YAML::Value << c.view.depth_min_m;
  e << YAML::Key << "depth_max_m" << YAML::Value << c.view.depth_max_m;
  e << YAML::Key << "depth_step_m" << YAML::Value << c.view.depth_step_m;
  e << YAML::EndMap;
  e << YAML::Key << "volume" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "nx" << YAML::Value << c.volume.nx << YAML::Key << "ny" << YAML::Value << c.volume.ny;
  e << YAML::Key << "nz" << YAML::Value << c.volume.nz << YAML::Key << "channels" << YAML::Value << c.volume.channels;
  e << YAML::EndMap;
  e << YAML::Key << "encoder3d" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "channels" << YAML::Value << YAML::Flow << c.encoder3d.channels;
  e << YAML::Key << "strides" << YAML::Value << YAML::Flow << c.encoder3d.strides;
  e << YAML::Key << "kind" << YAML::Value << c.encoder3d.kind;
  if (!c.encoder3d.blocks.empty()) e << YAML::Key << "blocks" << YAML::Value << YAML::Flow << c.encoder3d.blocks;
  e << YAML::Key << "final_kernel" << YAML::Value << c.encoder3d.final_kernel;
  e << YAML::EndMap;
  e << YAML::Key << "forecast" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "use_ego_state" << YAML::Value << c.forecast.use_ego_state;
  e << YAML::Key << "plan_hidden" << YAML::Value << c.forecast.plan_hidden;
  e << YAML::EndMap;
  e << YAML::Key << "trajectory" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "channels" << YAML::Value << YAML::Flow << c.trajectory.channels;
  e << YAML::EndMap;
  e << YAML::Key << "occ_head" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "kernel" << YAML::Value << c.occ_head.kernel;
  e << YAML::Key << "hidden1" << YAML::Value << c.occ_head.hidden1;
  e << YAML::Key << "hidden2" << YAML::Value << c.occ_head.hidden2;
  e << YAML::Key << "free_logit_margin" << YAML::Value << c.occ_head.free_logit_margin;
  e << YAML::EndMap;
  e << YAML::Key << "output" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "nx" << YAML::Value << c.output.nx << YAML::Key << "ny" << YAML::Value << c.output.ny;
  e << YAML::Key << "nz" << YAML::Value << c.output.nz;
  e << YAML::Key << "fields_hidden" << YAML::Value << c.output.fields_hidden;
  e << YAML::EndMap;
  e << YAML::Key << "render" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "near_m" << YAML::Value << c.render.near_m;
  e << YAML::Key << "far_m" << YAML::Value << c.render.far_m;
  e << YAML::Key << "step_m" << YAML::Value << c.render.step_m;
  e << YAML::Key << "rays_per_step" << YAML::Value << c.render.rays_per_step;
  e << YAML::Key << "neighbor_frames" << YAML::Value << c.render.neighbor_frames;
  e << YAML::Key << "neighbor_weight" << YAML::Value << c.render.neighbor_weight;
  e << YAML::Key << "contraction_radius_m" << YAML::Value << c.render.contraction_radius_m;
  e << YAML::Key << "alpha_init" << YAML::Value << c.render.alpha_init;
  e << YAML::Key << "density_threshold" << YAML::Value << c.render.density_threshold;
  e << YAML::Key << "sampling" << YAML::Value
    << (c.render.sampling == FieldSampling::kNearest ? "nearest" : "trilinear");
  e << YAML::EndMap;
  e << YAML::Key << "loss" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "silog" << YAML::Value << c.loss.silog;
  e << YAML::Key << "semantic" << YAML::Value << c.loss.semantic;
  e << YAML::Key << "rgb" << YAML::Value << c.loss.rgb;
  e << YAML::Key << "distortion" << YAML::Value << c.loss.distortion;
  e << YAML::Key << "entropy" << YAML::Value << c.loss.entropy;
  e << YAML::Key << "lss_depth" << YAML::Value << c.loss.lss_depth;
  e << YAML::Key << "silog_variance_focus" << YAML::Value << c.loss.silog_variance_focus;
  e << YAML::Key << "focal" << YAML::Value << c.loss.focal;
  e << YAML::Key << "lovasz" << YAML::Value << c.loss.lovasz;
  e << YAML::Key << "sem_scal" << YAML::Value << c.loss.sem_scal;
  e << YAML::Key << "geo_scal" << YAML::Value << c.loss.geo_scal;
  e << YAML::Key << "trajectory" << YAML::Value << c.loss.trajectory;
  e << YAML::Key << "focal_gamma" << YAML::Value << c.loss.focal_gamma;
  e << YAML::Key << "focal_alpha" << YAML::Value << c.loss.focal_alpha;
  e << YAML::Key << "focal_scale" << YAML::Value << c.loss.focal_scale;
  e << YAML::Key << "focal_free_weight" << YAML::Value << c.loss.focal_free_weight;
  e << YAML::EndMap;
  e << YAML::Key << "train" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "lr" << YAML::Value << c.train.lr;
  e << YAML::Key << "weight_decay" << YAML::Value << c.train.weight_decay;
  e << YAML::Key << "grad_clip" << YAML::Value << c.train.grad_clip;
  e << YAML::Key << "pretrain_epochs" << YAML::Value << c.train.pretrain_epochs;
  e << YAML::Key << "finetune_epochs" << YAML::Value << c.train.finetune_epochs;
  e << YAML::Key << "seed" << YAML::Value << c.train.seed;
  e << YAML::Key << "threads" << YAML::Value << c.train.threads;
  e << YAML::Key << "batch_size" << YAML::Value << c.train.batch_size;
  e << YAML::Key << "curriculum" << YAML::Value << c.train.curriculum;
  e << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace occloop::model
