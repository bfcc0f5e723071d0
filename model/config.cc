#include "model/config.h"

#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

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

// Every key of the config file, once: Fields(archive, &section) names each
// key of a section in file order, and says whether it is required, for the
// two archives below (ConfigReader parses, ConfigWriter writes). An archive
// has Required and Optional (a scalar or a list of ints), OptionalOmittedWhenEmpty
// (a list the writer leaves out when empty), Sampling (the enum as its word)
// and RequiredSection/OptionalSection (a nested mapping).

template <class Archive>
void Fields(Archive& a, BackboneConfig* c) {
  a.Optional("stem_channels", &c->stem_channels);
  a.Optional("stem_pool", &c->stem_pool);
  a.Optional("block", &c->block);
  a.Required("channels", &c->channels);
  a.Required("blocks", &c->blocks);
  a.Required("strides", &c->strides);
  a.Optional("neck_channels", &c->neck_channels);
}

template <class Archive>
void Fields(Archive& a, ViewTransformerConfig* c) {
  a.Optional("depth_min_m", &c->depth_min_m);
  a.Optional("depth_max_m", &c->depth_max_m);
  a.Optional("depth_step_m", &c->depth_step_m);
}

template <class Archive>
void Fields(Archive& a, VolumeConfig* c) {
  a.Required("nx", &c->nx);
  a.Required("ny", &c->ny);
  a.Required("nz", &c->nz);
  a.Required("channels", &c->channels);
}

template <class Archive>
void Fields(Archive& a, Encoder3dConfig* c) {
  a.Required("channels", &c->channels);
  a.Required("strides", &c->strides);
  a.Optional("kind", &c->kind);
  a.OptionalOmittedWhenEmpty("blocks", &c->blocks);
  a.Optional("final_kernel", &c->final_kernel);
}

template <class Archive>
void Fields(Archive& a, ForecastConfig* c) {
  a.Optional("use_ego_state", &c->use_ego_state);
  a.Optional("plan_hidden", &c->plan_hidden);
}

template <class Archive>
void Fields(Archive& a, TrajectoryConfig* c) {
  a.Optional("channels", &c->channels);
  a.Optional("prior", &c->prior);
}

template <class Archive>
void Fields(Archive& a, OccHeadConfig* c) {
  a.Optional("kernel", &c->kernel);
  a.Optional("hidden1", &c->hidden1);
  a.Optional("hidden2", &c->hidden2);
  a.Optional("free_logit_margin", &c->free_logit_margin);
}

template <class Archive>
void Fields(Archive& a, OutputConfig* c) {
  a.Optional("nx", &c->nx);
  a.Optional("ny", &c->ny);
  a.Optional("nz", &c->nz);
  a.Optional("fields_hidden", &c->fields_hidden);
}

template <class Archive>
void Fields(Archive& a, RenderConfig* c) {
  a.Optional("near_m", &c->near_m);
  a.Optional("far_m", &c->far_m);
  a.Optional("step_m", &c->step_m);
  a.Optional("rays_per_step", &c->rays_per_step);
  a.Optional("neighbor_frames", &c->neighbor_frames);
  a.Optional("neighbor_weight", &c->neighbor_weight);
  a.Optional("contraction_radius_m", &c->contraction_radius_m);
  a.Optional("alpha_init", &c->alpha_init);
  a.Optional("density_threshold", &c->density_threshold);
  a.Sampling("sampling", &c->sampling);
}

template <class Archive>
void Fields(Archive& a, LossConfig* c) {
  a.Optional("silog", &c->silog);
  a.Optional("semantic", &c->semantic);
  a.Optional("rgb", &c->rgb);
  a.Optional("distortion", &c->distortion);
  a.Optional("entropy", &c->entropy);
  a.Optional("lss_depth", &c->lss_depth);
  a.Optional("silog_variance_focus", &c->silog_variance_focus);
  a.Optional("focal", &c->focal);
  a.Optional("lovasz", &c->lovasz);
  a.Optional("sem_scal", &c->sem_scal);
  a.Optional("geo_scal", &c->geo_scal);
  a.Optional("trajectory", &c->trajectory);
  a.Optional("focal_gamma", &c->focal_gamma);
  a.Optional("focal_alpha", &c->focal_alpha);
  a.Optional("focal_scale", &c->focal_scale);
  a.Optional("focal_free_weight", &c->focal_free_weight);
}

template <class Archive>
void Fields(Archive& a, TrainConfig* c) {
  a.Optional("lr", &c->lr);
  a.Optional("weight_decay", &c->weight_decay);
  a.Optional("grad_clip", &c->grad_clip);
  a.Optional("pretrain_epochs", &c->pretrain_epochs);
  a.Optional("finetune_epochs", &c->finetune_epochs);
  a.Optional("seed", &c->seed);
  a.Optional("threads", &c->threads);
  a.Optional("batch_size", &c->batch_size);
  a.Optional("curriculum", &c->curriculum);
  a.Optional("ego_state_dropout", &c->ego_state_dropout);
  a.Optional("trainable", &c->trainable);
  a.Optional("reset_trajectory_output", &c->reset_trajectory_output);
  a.Optional("reset_forecast_output", &c->reset_forecast_output);
}

template <class Archive>
void Fields(Archive& a, PreWorldConfig* c) {
  a.Required("name", &c->name);
  a.Required("image_width", &c->image_width);
  a.Required("image_height", &c->image_height);
  a.Optional("num_cameras", &c->num_cameras);
  a.Optional("history_frames", &c->history_frames);
  a.RequiredSection("backbone", &c->backbone);
  a.OptionalSection("view", &c->view);
  a.RequiredSection("volume", &c->volume);
  a.RequiredSection("encoder3d", &c->encoder3d);
  a.OptionalSection("forecast", &c->forecast);
  a.OptionalSection("trajectory", &c->trajectory);
  a.OptionalSection("occ_head", &c->occ_head);
  a.OptionalSection("output", &c->output);
  a.OptionalSection("render", &c->render);
  a.OptionalSection("loss", &c->loss);
  a.OptionalSection("train", &c->train);
}

// Reads a mapping's keys into a section's struct: absent optional keys keep
// the struct's values; each mapping fails on unknown keys (YamlMap::Finish).
class ConfigReader {
 public:
  explicit ConfigReader(YamlMap* map) : map_(map) {}

  template <class T>
  void Required(const char* key, T* value) { *value = map_->Required<T>(key); }
  void Required(const char* key, std::vector<int>* value) { *value = map_->List<int>(key, true); }
  template <class T>
  void Optional(const char* key, T* value) { *value = map_->Optional<T>(key, *value); }
  void Optional(const char* key, std::vector<int>* value) {
    if (map_->Has(key)) *value = map_->List<int>(key);
    else map_->Optional<int>(key, 0);  // marks as read
  }
  void OptionalOmittedWhenEmpty(const char* key, std::vector<int>* value) { Optional(key, value); }
  /// @throws InputError for a word other than trilinear or nearest.
  void Sampling(const char* key, FieldSampling* value) {
    const std::string word = map_->Optional<std::string>(key, "trilinear");
    if (word == "nearest") {
      *value = FieldSampling::kNearest;
    } else if (word != "trilinear") {
      map_->Fail(key, "expected trilinear or nearest, got '" + word + "'");
    }
  }
  template <class Section>
  void RequiredSection(const char* key, Section* section) { Read(map_->Map(key), section); }
  template <class Section>
  void OptionalSection(const char* key, Section* section) {
    if (std::optional<YamlMap> m = map_->MaybeMap(key)) Read(std::move(*m), section);
  }

  /// Fields of `section` from `map`, then the unknown-key check.
  template <class Section>
  static void Read(YamlMap map, Section* section) {
    ConfigReader reader(&map);
    Fields(reader, section);
    map.Finish();
  }

 private:
  YamlMap* map_;
};

// Writes every key (optional ones too) in file order; lists in flow style.
class ConfigWriter {
 public:
  explicit ConfigWriter(YAML::Emitter* e) : e_(e) {}

  template <class T>
  void Required(const char* key, T* value) { Optional(key, value); }
  template <class T>
  void Optional(const char* key, T* value) { *e_ << YAML::Key << key << YAML::Value << *value; }
  void Optional(const char* key, std::vector<int>* value) { *e_ << YAML::Key << key << YAML::Value << YAML::Flow << *value; }
  void OptionalOmittedWhenEmpty(const char* key, std::vector<int>* value) {
    if (!value->empty()) Optional(key, value);
  }
  void Sampling(const char* key, FieldSampling* value) {
    *e_ << YAML::Key << key << YAML::Value << (*value == FieldSampling::kNearest ? "nearest" : "trilinear");
  }
  template <class Section>
  void RequiredSection(const char* key, Section* section) { OptionalSection(key, section); }
  template <class Section>
  void OptionalSection(const char* key, Section* section) {
    *e_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    Fields(*this, section);
    *e_ << YAML::EndMap;
  }

 private:
  YAML::Emitter* e_;
};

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
  Check(trajectory.prior == "none" || trajectory.prior == "constant-velocity", "trajectory.prior",
        "expected none or constant-velocity, got '" + trajectory.prior + "'");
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
  Check(train.ego_state_dropout >= 0 && train.ego_state_dropout <= 1, "train.ego_state_dropout",
        "expected a probability in [0, 1], got " + std::to_string(train.ego_state_dropout));
  Check(train.trainable == "all" || train.trainable == "trajectory" || train.trainable == "forecast", "train.trainable",
        "expected all, trajectory or forecast, got '" + train.trainable + "'");
  Check(train.trainable == "all" || loss.trajectory > 0, "train.trainable",
        "training the trajectory branch alone needs loss.trajectory > 0");
}

PreWorldConfig ParsePreWorldConfig(const std::string& yaml_text, const std::string& file_label) {
  PreWorldConfig c;
  ConfigReader::Read(YamlMap::LoadString(yaml_text, file_label), &c);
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
  PreWorldConfig copy = c;  // Fields hands out field addresses; c stays untouched
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::BeginMap;
  ConfigWriter writer(&e);
  Fields(writer, &copy);
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace occloop::model
