#include "model/preworld_net.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "core/time_base.h"

namespace occloop::model {
namespace nn = torch::nn;
namespace F = torch::nn::functional;

OccGridSpec ModelGridSpec(const VolumeConfig& v) {
  OccGridSpec g = Occ3dGrid();
  g.voxel_size_m = (g.x_max_m - g.x_min_m) / v.nx;
  g.nx = v.nx;
  g.ny = v.ny;
  g.nz = v.nz;
  g.Validate();
  return g;
}

OccGridSpec OutputGridSpec(const PreWorldConfig& c) {
  if (!c.ChannelToHeight()) return ModelGridSpec(c.volume);
  return CoarserGrid(Occ3dGrid(), c.output.nx, c.output.ny, c.output.nz);
}

// ------------------------------------------------------------------ lift

LiftGeometry ComputeLiftGeometry(const std::vector<CameraSpec>& cameras, int image_w, int image_h, int feat_w,
                                 int feat_h, const ViewTransformerConfig& view, const OccGridSpec& grid) {
  if (feat_w <= 0 || feat_h <= 0 || image_w % feat_w != 0 || image_h % feat_h != 0) {
    throw std::invalid_argument("ComputeLiftGeometry: feature size " + std::to_string(feat_w) + "x" +
                                std::to_string(feat_h) + " does not divide image size " + std::to_string(image_w) +
                                "x" + std::to_string(image_h));
  }
  const double sx = static_cast<double>(image_w) / feat_w;
  const double sy = static_cast<double>(image_h) / feat_h;
  const int D = view.num_bins();
  std::vector<int64_t> rows, ctx_rows, voxels;
  for (size_t n = 0; n < cameras.size(); ++n) {
    const PinholeIntrinsics& K = cameras[n].intrinsics;
    const Isometry3& X_EC = cameras[n].X_EC;
    for (int d = 0; d < D; ++d) {
      const double z = view.depth_min_m + d * view.depth_step_m;
      for (int v = 0; v < feat_h; ++v) {
        const double py = (v + 0.5) * sy - 0.5;
        for (int u = 0; u < feat_w; ++u) {
          const double px = (u + 0.5) * sx - 0.5;
          const Vec3 p_C((px - K.cx) / K.fx * z, (py - K.cy) / K.fy * z, z);
          const Vec3 p_E = X_EC * p_C;
          int i, j, k;
          if (!grid.VoxelOf(p_E.x(), p_E.y(), p_E.z(), &i, &j, &k)) continue;
          rows.push_back(((static_cast<int64_t>(n) * D + d) * feat_h + v) * feat_w + u);
          ctx_rows.push_back((static_cast<int64_t>(n) * feat_h + v) * feat_w + u);
          voxels.push_back(static_cast<int64_t>(grid.Index(i, j, k)));
        }
      }
    }
  }
  LiftGeometry g;
  auto opts = torch::TensorOptions().dtype(torch::kInt64);
  g.rows = torch::tensor(rows, opts);
  g.context_rows = torch::tensor(ctx_rows, opts);
  g.voxels = torch::tensor(voxels, opts);
  const int64_t P = static_cast<int64_t>(voxels.size());
  g.pool = torch::sparse_coo_tensor(torch::stack({g.voxels, torch::arange(P, opts)}), torch::ones({P}),
                                    {static_cast<int64_t>(grid.num_voxels()), P})
               .coalesce();
  g.num_cameras = static_cast<int>(cameras.size());
  g.num_bins = D;
  g.feat_h = feat_h;
  g.feat_w = feat_w;
  return g;
}

torch::Tensor LiftToVolume(const torch::Tensor& depth, const torch::Tensor& context, const LiftGeometry& geometry,
                           const OccGridSpec& grid) {
  const int64_t B = depth.size(0), N = depth.size(1), D = depth.size(2), h = depth.size(3), w = depth.size(4);
  const int64_t C = context.size(2);
  if (N != geometry.num_cameras || D != geometry.num_bins || h != geometry.feat_h || w != geometry.feat_w) {
    throw std::invalid_argument("LiftToVolume: depth shape [" + std::to_string(N) + ", " + std::to_string(D) + ", " +
                                std::to_string(h) + ", " + std::to_string(w) + "] does not match the lift geometry");
  }
  auto d_rows = depth.reshape({B, N * D * h * w}).index_select(1, geometry.rows);                  // [B, P]
  auto c_rows = context.permute({0, 1, 3, 4, 2}).reshape({B, N * h * w, C}).index_select(1, geometry.context_rows);  // [B, P, C]
  auto feat = d_rows.unsqueeze(-1) * c_rows;  // [B, P, C]
  std::vector<torch::Tensor> outs;
  for (int64_t b = 0; b < B; ++b) outs.push_back(torch::mm(geometry.pool, feat[b]));  // [V, C]
  auto out = torch::stack(outs);
  return out.view({B, grid.nx, grid.ny, grid.nz, C}).permute({0, 4, 1, 2, 3}).contiguous();
}

namespace {
// Voxel centres [X, Y, Z, 3] of the grid (ego metres).
torch::Tensor VoxelCentres(const OccGridSpec& g, torch::Dtype dtype) {
  auto opts = torch::TensorOptions().dtype(dtype);
  auto xs = (torch::arange(g.nx, opts) + 0.5) * g.voxel_size_m + g.x_min_m;
  auto ys = (torch::arange(g.ny, opts) + 0.5) * g.voxel_size_m + g.y_min_m;
  auto zs = (torch::arange(g.nz, opts) + 0.5) * g.dz_m() + g.z_min_m;
  auto mesh = torch::meshgrid({xs, ys, zs}, "ij");
  return torch::stack({mesh[0], mesh[1], mesh[2]}, -1);
}

}  // namespace

namespace {
// Trilinear interpolation of channels-last values [V, K] on the grid's voxel
// centres at ego points [P, 3] with zeros outside (grid_sample's
// align_corners=false, zero padding), as a sparse-dense product built in
// plain C++ (the points carry no gradient): on this
// libtorch build it is ~10x faster than grid_sample's 3D CPU kernel or
// gathers (index_select) of the 8 corners, forward and backward.
torch::Tensor Trilinear(const torch::Tensor& values, const torch::Tensor& points, const OccGridSpec& g,
                        bool nearest = false) {
  const int64_t P = points.size(0);
  auto pts = points.detach().to(torch::kFloat64).contiguous();
  const double* p = pts.data_ptr<double>();
  const int64_t n[3] = {g.nx, g.ny, g.nz};
  const double lo[3] = {g.x_min_m, g.y_min_m, g.z_min_m};
  const double edge[3] = {g.voxel_size_m, g.voxel_size_m, g.dz_m()};
  std::vector<int64_t> rows, cols;
  std::vector<double> vals;
  rows.reserve(P * 8);
  cols.reserve(P * 8);
  vals.reserve(P * 8);
  for (int64_t r = 0; r < P; ++r) {
    int64_t i0[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
      if (nearest) {  // the voxel holding the point: all weight on the lower corner
        i0[a] = static_cast<int64_t>(std::floor((p[3 * r + a] - lo[a]) / edge[a]));
        f[a] = 0.0;
        continue;
      }
      const double u = (p[3 * r + a] - lo[a]) / edge[a] - 0.5;
      const double fl = std::floor(u);
      i0[a] = static_cast<int64_t>(fl);
      f[a] = u - fl;
    }
    // Corners in increasing flat index (x slowest), so the matrix is coalesced.
    for (int cx = 0; cx < 2; ++cx) {
      const int64_t i = i0[0] + cx;
      if (i < 0 || i >= n[0]) continue;
      for (int cy = 0; cy < 2; ++cy) {
        const int64_t j = i0[1] + cy;
        if (j < 0 || j >= n[1]) continue;
        for (int cz = 0; cz < 2; ++cz) {
          const int64_t k = i0[2] + cz;
          if (k < 0 || k >= n[2]) continue;
          const double w = (cx ? f[0] : 1 - f[0]) * (cy ? f[1] : 1 - f[1]) * (cz ? f[2] : 1 - f[2]);
          if (w == 0.0) continue;
          rows.push_back(r);
          cols.push_back((i * n[1] + j) * n[2] + k);
          vals.push_back(w);
        }
      }
    }
  }
  const int64_t nnz = static_cast<int64_t>(rows.size());
  auto idx = torch::empty({2, nnz}, torch::kInt64);
  std::copy(rows.begin(), rows.end(), idx.data_ptr<int64_t>());
  std::copy(cols.begin(), cols.end(), idx.data_ptr<int64_t>() + nnz);
  auto w = torch::from_blob(vals.data(), {nnz}, torch::kFloat64).to(values.scalar_type(), /*non_blocking=*/false, /*copy=*/true);
  auto S = torch::sparse_coo_tensor(idx, w, {P, values.size(0)}, torch::TensorOptions().dtype(values.scalar_type()))
               ._coalesced_(true);
  return torch::mm(S, values);
}
}  // namespace

torch::Tensor AlignVolume(const torch::Tensor& volume, const torch::Tensor& X_PQ, const OccGridSpec& grid) {
  const int64_t B = volume.size(0), C = volume.size(1);
  auto centres = VoxelCentres(grid, volume.scalar_type()).view({-1, 3});  // [V, 3]
  std::vector<torch::Tensor> out;
  for (int64_t b = 0; b < B; ++b) {
    auto X = X_PQ[b].to(volume.scalar_type());
    auto R = X.narrow(0, 0, 3).narrow(1, 0, 3);
    auto t = X.narrow(0, 0, 3).select(1, 3);
    auto p_P = torch::matmul(centres, R.t()) + t;
    auto values = volume[b].reshape({C, -1}).t().contiguous();  // [V, C]
    out.push_back(Trilinear(values, p_P, grid).t().reshape({C, grid.nx, grid.ny, grid.nz}));
  }
  return torch::stack(out);
}

// ------------------------------------------------------------- rendering

RenderOutput Composite(const torch::Tensor& sigma, const torch::Tensor& t, double delta, const torch::Tensor& values) {
  RenderOutput out;
  auto sd = sigma * delta;
  auto alpha = 1 - torch::exp(-sd);
  auto transmittance = torch::exp(-(torch::cumsum(sd, 1) - sd));
  out.weights = transmittance * alpha;
  out.t = t;
  out.delta = delta;
  out.range = (out.weights * t.unsqueeze(0)).sum(1);
  out.transmittance_last = torch::exp(-sd.sum(1));
  if (values.defined()) {
    auto wv = (out.weights.unsqueeze(-1) * values).sum(1);
    out.semantic = wv.narrow(1, 0, kNumSemantic);
    if (wv.size(1) >= kNumSemantic + 3) out.rgb = wv.narrow(1, kNumSemantic, 3);
  }
  return out;
}

torch::Tensor SampleFields(const torch::Tensor& fields, const torch::Tensor& points, const OccGridSpec& grid,
                           FieldSampling sampling) {
  auto values = fields.reshape({fields.size(0), -1}).t().contiguous();  // [V, K]
  return Trilinear(values, points, grid, sampling == FieldSampling::kNearest);
}

torch::Tensor DensityToSigma(const torch::Tensor& density, const RenderConfig& config, const OccGridSpec& grid) {
  const double shift = std::log(config.alpha_init / (1.0 - config.alpha_init));
  return torch::nn::functional::softplus(density + shift) / std::min(grid.voxel_size_m, grid.dz_m());
}

RenderOutput RenderFields(const torch::Tensor& fields, const torch::Tensor& origins, const torch::Tensor& dirs,
                          const RenderConfig& config, const OccGridSpec& grid) {
  const int64_t M = static_cast<int64_t>(std::floor((config.far_m - config.near_m) / config.step_m));
  const int64_t R = origins.size(0);
  auto t = torch::arange(M, fields.options()) * config.step_m + config.near_m;  // [M]
  auto pts = origins.unsqueeze(1) + dirs.unsqueeze(1) * t.view({1, M, 1});      // [R, M, 3]
  auto s = SampleFields(fields, pts.view({R * M, 3}), grid, config.sampling).view({R, M, fields.size(0)});
  auto sigma = DensityToSigma(s.select(2, 0), config, grid);
  auto values = s.narrow(2, 1, fields.size(0) - 1);
  return Composite(sigma, t, config.step_m, values);
}

// --------------------------------------------------------------- blocks

namespace {

// A residual block's projection shortcut: 1x1 convolution (no bias) + BN.
nn::Sequential Shortcut2d(int in, int out, int stride) {
  return nn::Sequential(nn::Conv2d(nn::Conv2dOptions(in, out, 1).stride(stride).bias(false)), nn::BatchNorm2d(out));
}

struct BasicBlock2dImpl : nn::Module {
  BasicBlock2dImpl(int in, int out, int stride) {
    conv1 = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(in, out, 3).stride(stride).padding(1).bias(false)));
    bn1 = register_module("bn1", nn::BatchNorm2d(out));
    conv2 = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(out, out, 3).padding(1).bias(false)));
    bn2 = register_module("bn2", nn::BatchNorm2d(out));
    if (in != out || stride != 1) down = register_module("down", Shortcut2d(in, out, stride));
  }
  torch::Tensor forward(torch::Tensor x) {
    auto y = torch::relu(bn1(conv1(x)));
    y = bn2(conv2(y));
    return torch::relu(y + (down ? down->forward(x) : x));
  }
  nn::Conv2d conv1{nullptr}, conv2{nullptr};
  nn::BatchNorm2d bn1{nullptr}, bn2{nullptr};
  nn::Sequential down{nullptr};
};
TORCH_MODULE(BasicBlock2d);

struct Bottleneck2dImpl : nn::Module {
  Bottleneck2dImpl(int in, int out, int stride) {
    const int width = out / 4;
    conv1 = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(in, width, 1).bias(false)));
    bn1 = register_module("bn1", nn::BatchNorm2d(width));
    conv2 = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(width, width, 3).stride(stride).padding(1).bias(false)));
    bn2 = register_module("bn2", nn::BatchNorm2d(width));
    conv3 = register_module("conv3", nn::Conv2d(nn::Conv2dOptions(width, out, 1).bias(false)));
    bn3 = register_module("bn3", nn::BatchNorm2d(out));
    if (in != out || stride != 1) down = register_module("down", Shortcut2d(in, out, stride));
  }
  torch::Tensor forward(torch::Tensor x) {
    auto y = torch::relu(bn1(conv1(x)));
    y = torch::relu(bn2(conv2(y)));
    y = bn3(conv3(y));
    return torch::relu(y + (down ? down->forward(x) : x));
  }
  nn::Conv2d conv1{nullptr}, conv2{nullptr}, conv3{nullptr};
  nn::BatchNorm2d bn1{nullptr}, bn2{nullptr}, bn3{nullptr};
  nn::Sequential down{nullptr};
};
TORCH_MODULE(Bottleneck2d);


void PushConvBnRelu2d(nn::Sequential& s, int in, int out, int k, int stride = 1) {
  s->push_back(nn::Conv2d(nn::Conv2dOptions(in, out, k).stride(stride).padding(k / 2).bias(false)));
  s->push_back(nn::BatchNorm2d(out));
  s->push_back(nn::ReLU());
}

}  // namespace

ImageEncoderImpl::ImageEncoderImpl(const BackboneConfig& c) {
  stem = nn::Sequential();
  PushConvBnRelu2d(stem, 3, c.stem_channels, 3, 2);
  stride = 2;
  if (c.stem_pool) {
    stem->push_back(nn::MaxPool2d(nn::MaxPool2dOptions(3).stride(2).padding(1)));
    stride *= 2;
  }
  register_module("stem", stem);
  int in = c.stem_channels;
  for (size_t s = 0; s < c.channels.size(); ++s) {
    nn::Sequential stage;
    for (int b = 0; b < c.blocks[s]; ++b) {
      const int st = b == 0 ? c.strides[s] : 1;
      if (c.block == "bottleneck") stage->push_back(Bottleneck2d(in, c.channels[s], st));
      else stage->push_back(BasicBlock2d(in, c.channels[s], st));
      in = c.channels[s];
    }
    if (s + 1 < c.channels.size()) stride *= c.strides[s];
    stages.push_back(register_module("stage" + std::to_string(s), stage));
  }
  const int n = static_cast<int>(c.channels.size());
  neck = nn::Sequential();
  PushConvBnRelu2d(neck, c.channels[n - 2] + c.channels[n - 1], c.neck_channels, 3);
  PushConvBnRelu2d(neck, c.neck_channels, c.neck_channels, 3);
  register_module("neck", neck);
}

torch::Tensor ImageEncoderImpl::forward(const torch::Tensor& x) {
  auto y = stem->forward(x);
  std::vector<torch::Tensor> outs;
  for (auto& s : stages) {
    y = s->forward(y);
    outs.push_back(y);
  }
  auto hi = outs[outs.size() - 2];
  auto lo = F::interpolate(outs.back(), F::InterpolateFuncOptions()
                                            .size(std::vector<int64_t>{hi.size(2), hi.size(3)})
                                            .mode(torch::kBilinear)
                                            .align_corners(false));
  return neck->forward(torch::cat({hi, lo}, 1));
}

Encoder3dImpl::Encoder3dImpl(int in_channels, int out_ch, const Encoder3dConfig& c, const VolumeConfig& v)
    : nz(v.nz), out_channels(out_ch) {
  int in = in_channels * nz;
  const int out_bev = out_ch * nz;
  for (size_t l = 0; l < c.channels.size(); ++l) {
    levels.push_back(register_module("level" + std::to_string(l),
                                     nn::Sequential(BasicBlock2d(in, c.channels[l], c.strides[l]))));
    laterals.push_back(
        register_module("lateral" + std::to_string(l), nn::Conv2d(nn::Conv2dOptions(c.channels[l], out_bev, 1))));
    in = c.channels[l];
  }
  if (c.strides[0] != 1) {
    // No level at full resolution: the FPN's finest lateral is the input itself.
    input_lateral = register_module("input_lateral", nn::Conv2d(nn::Conv2dOptions(in_channels * nz, out_bev, 1)));
  }
  final_conv = register_module(
      "final_conv",
      nn::Sequential(nn::Conv2d(nn::Conv2dOptions(out_bev, out_bev, c.final_kernel).padding(c.final_kernel / 2)),
                     nn::ReLU()));
}

torch::Tensor Encoder3dImpl::forward(const torch::Tensor& x) {
  const int64_t B = x.size(0), C = x.size(1), X = x.size(2), Y = x.size(3), Z = x.size(4);
  // [B, C, X, Y, Z] -> [B, C * Z, X, Y] (channel c * Z + z).
  auto y = x.permute({0, 1, 4, 2, 3}).reshape({B, C * Z, X, Y});
  const torch::Tensor input = y;
  std::vector<torch::Tensor> outs;
  for (auto& l : levels) {
    y = l->forward(y);
    outs.push_back(y);
  }
  auto up = [](const torch::Tensor& t, int64_t h, int64_t w) {
    if (t.size(2) == h && t.size(3) == w) return t;
    return F::interpolate(t, F::InterpolateFuncOptions()
                                 .size(std::vector<int64_t>{h, w})
                                 .mode(torch::kBilinear)
                                 .align_corners(false));
  };
  auto top = laterals.back()->forward(outs.back());
  for (int l = static_cast<int>(outs.size()) - 2; l >= 0; --l) {
    top = up(top, outs[l].size(2), outs[l].size(3)) + laterals[l]->forward(outs[l]);
  }
  top = up(top, X, Y);
  if (input_lateral) top = top + input_lateral->forward(input);
  top = final_conv->forward(top);
  return top.view({B, out_channels, Z, X, Y}).permute({0, 1, 3, 4, 2}).contiguous();
}

namespace {
// BasicBlock3D of the authors' CustomResNet3D: 3x3x3 conv (stride s) + BN +
// ReLU, 3x3x3 conv + BN, plus the shortcut (a 3x3x3 conv + BN projection
// when `project`), ReLU.
struct BasicBlock3dImpl : nn::Module {
  BasicBlock3dImpl(int in, int out, int stride, bool project) {
    conv1 = register_module("conv1", nn::Conv3d(nn::Conv3dOptions(in, out, 3).stride(stride).padding(1).bias(false)));
    bn1 = register_module("bn1", nn::BatchNorm3d(out));
    conv2 = register_module("conv2", nn::Conv3d(nn::Conv3dOptions(out, out, 3).padding(1).bias(false)));
    bn2 = register_module("bn2", nn::BatchNorm3d(out));
    if (project) {
      down = register_module("down", nn::Sequential(nn::Conv3d(nn::Conv3dOptions(in, out, 3).stride(stride).padding(1).bias(false)),
                                                    nn::BatchNorm3d(out)));
    }
  }
  torch::Tensor forward(torch::Tensor x) {
    auto y = bn2(conv2(torch::relu(bn1(conv1(x)))));
    return torch::relu(y + (down ? down->forward(x) : x));
  }
  nn::Conv3d conv1{nullptr}, conv2{nullptr};
  nn::BatchNorm3d bn1{nullptr}, bn2{nullptr};
  nn::Sequential down{nullptr};
};
TORCH_MODULE(BasicBlock3d);
}  // namespace

ResNet3dEncoderImpl::ResNet3dEncoderImpl(int in_channels, int out_channels, const Encoder3dConfig& c) {
  int in = in_channels, sum = 0;
  for (size_t l = 0; l < c.channels.size(); ++l) {
    nn::Sequential stage;
    for (int b = 0; b < c.blocks[l]; ++b) {
      stage->push_back(BasicBlock3d(b == 0 ? in : c.channels[l], c.channels[l], b == 0 ? c.strides[l] : 1, b == 0));
    }
    stages.push_back(register_module("stage" + std::to_string(l), stage));
    in = c.channels[l];
    sum += c.channels[l];
  }
  fuse = register_module("fuse", nn::Sequential(nn::Conv3d(nn::Conv3dOptions(sum, out_channels, 1).bias(false)),
                                                nn::BatchNorm3d(out_channels), nn::ReLU()));
  final_conv = register_module(
      "final_conv", nn::Sequential(nn::Conv3d(nn::Conv3dOptions(out_channels, out_channels, c.final_kernel)
                                                  .padding(c.final_kernel / 2)),
                                   nn::ReLU()));
}

torch::Tensor ResNet3dEncoderImpl::forward(const torch::Tensor& x) {
  std::vector<torch::Tensor> outs;
  torch::Tensor y = x;
  for (auto& s : stages) {
    y = s->forward(y);
    outs.push_back(y);
  }
  std::vector<int64_t> size = {outs[0].size(2), outs[0].size(3), outs[0].size(4)};
  for (auto& o : outs) {
    if (o.size(2) != size[0] || o.size(3) != size[1] || o.size(4) != size[2]) {
      o = F::interpolate(o, F::InterpolateFuncOptions().size(size).mode(torch::kTrilinear).align_corners(true));
    }
  }
  y = fuse->forward(torch::cat(outs, 1));
  y = final_conv->forward(y);
  if (y.size(2) != x.size(2) || y.size(3) != x.size(3) || y.size(4) != x.size(4)) {
    y = F::interpolate(y, F::InterpolateFuncOptions()
                              .size(std::vector<int64_t>{x.size(2), x.size(3), x.size(4)})
                              .mode(torch::kTrilinear)
                              .align_corners(true));
  }
  return y;
}

// ------------------------------------------------------------------ net

torch::Tensor ChannelLinear(const nn::Linear& layer, const torch::Tensor& volume) {
  auto sizes = volume.sizes().vec();
  auto x = volume.flatten(2);  // [B, C, V]
  auto y = torch::matmul(layer->weight, x);
  if (layer->bias.defined()) y = y + layer->bias.view({1, -1, 1});
  sizes[1] = layer->weight.size(0);
  return y.view(sizes);
}

BevHeightHeadImpl::BevHeightHeadImpl(int in_bev, int hidden1, int hidden2, int outs, const OccGridSpec& g)
    : outputs(outs), out_nx(g.nx), out_ny(g.ny), out_nz(g.nz) {
  pre = nn::Sequential();
  PushConvBnRelu2d(pre, in_bev, hidden1, 3);
  register_module("pre", pre);
  post = nn::Sequential();
  PushConvBnRelu2d(post, hidden1, hidden2, 1);
  post->push_back(nn::Conv2d(nn::Conv2dOptions(hidden2, outs * out_nz, 1)));
  register_module("post", post);
}

torch::Tensor BevHeightHeadImpl::Hidden(const torch::Tensor& x) {
  const int64_t B = x.size(0), C = x.size(1), X = x.size(2), Y = x.size(3), Z = x.size(4);
  auto y = pre->forward(x.permute({0, 1, 4, 2, 3}).reshape({B, C * Z, X, Y}));
  if (y.size(2) != out_nx || y.size(3) != out_ny) {
    y = F::interpolate(y, F::InterpolateFuncOptions()
                              .size(std::vector<int64_t>{out_nx, out_ny})
                              .mode(torch::kBilinear)
                              .align_corners(false));
  }
  auto m = post->begin();
  for (size_t n = 0; n + 1 < post->size(); ++n, ++m) y = m->forward(y);
  return y;
}

nn::Conv2d BevHeightHeadImpl::Last() const {
  return nn::Conv2d(std::dynamic_pointer_cast<nn::Conv2dImpl>(post->ptr(post->size() - 1)));
}

torch::Tensor BevHeightHeadImpl::HeightMajor(const torch::Tensor& x) {
  auto y = Last()->forward(Hidden(x));  // [B, outputs * nz, X', Y']
  return y.view({x.size(0), outputs, out_nz, out_nx, out_ny});
}

torch::Tensor BevHeightHeadImpl::forward(const torch::Tensor& x) {
  return HeightMajor(x).permute({0, 1, 3, 4, 2}).contiguous();
}

PreWorldNetImpl::PreWorldNetImpl(const PreWorldConfig& c)
    : config(c), grid(ModelGridSpec(c.volume)), out_grid(OutputGridSpec(c)) {
  c.Validate();
  const int C = c.volume.channels;
  const int D = c.view.num_bins();
  image_encoder = register_module("image_encoder", ImageEncoder(c.backbone));
  depth_net = nn::Sequential();
  PushConvBnRelu2d(depth_net, c.backbone.neck_channels, c.backbone.neck_channels, 3);
  depth_net->push_back(nn::Conv2d(nn::Conv2dOptions(c.backbone.neck_channels, D + C, 1)));
  register_module("depth_net", depth_net);
  if (c.encoder3d.kind == "resnet3d") {
    encoder_resnet3d = register_module("encoder_resnet3d", ResNet3dEncoder(C * (1 + c.history_frames), C, c.encoder3d));
  } else {
    encoder3d = register_module("encoder3d", Encoder3d(C * (1 + c.history_frames), C, c.encoder3d, c.volume));
  }
  plan_head = register_module(
      "plan_head", nn::Sequential(nn::Linear(21, c.forecast.plan_hidden), nn::ReLU(),
                                  nn::Linear(c.forecast.plan_hidden, c.forecast.plan_hidden), nn::ReLU(),
                                  nn::Linear(c.forecast.plan_hidden, C)));
  // fusion_head Linear(2C -> 4C) split into its volume and ego halves (the ego
  // half is the same for every voxel), Softplus, Linear(4C -> C).
  fusion_volume = register_module("fusion_volume", nn::Linear(C, 4 * C));
  fusion_ego = register_module("fusion_ego", nn::Linear(nn::LinearOptions(C, 4 * C).bias(false)));
  fusion_out = register_module("fusion_out", nn::Linear(4 * C, C));
  // Trajectory branch: three k2/s2 Conv3d (a dimension already 1 keeps size).
  {
    traj_convs = nn::Sequential();
    std::vector<int64_t> size = {c.volume.nx, c.volume.ny, c.volume.nz};
    int in = C;
    for (int ch : c.trajectory.channels) {
      std::vector<int64_t> k(3);
      for (int a = 0; a < 3; ++a) {
        k[a] = size[a] >= 2 ? 2 : 1;
        size[a] /= k[a];
      }
      // No activation between the convolutions, as the authors' branch.
      traj_convs->push_back(nn::Conv3d(nn::Conv3dOptions(in, ch, k).stride(k)));
      in = ch;
    }
    register_module("traj_convs", traj_convs);
    const int T = c.trajectory.channels.back();
    ego_fusion_head = register_module(
        "ego_fusion_head", nn::Sequential(nn::Linear(C + T, 8 * C), nn::Softplus(), nn::Linear(8 * C, 4 * C),
                                          nn::Softplus(), nn::Linear(4 * C, 2 * C), nn::Softplus(), nn::Linear(2 * C, C)));
    traj_head = register_module("traj_head", nn::Sequential(nn::Linear(C, 2 * C), nn::Softplus(), nn::Linear(2 * C, 2)));
  }
  const auto& h = c.occ_head;
  if (c.ChannelToHeight()) {
    const int bev = C * c.volume.nz;
    occ_bev = register_module("occ_bev", BevHeightHead(bev, h.hidden1, h.hidden2, kNumOcc3dClasses, out_grid));
    fields_bev = register_module(
        "fields_bev", BevHeightHead(bev, c.output.fields_hidden, c.output.fields_hidden, kNumFields, out_grid));
  } else {
    occ_head = register_module(
        "occ_head",
        nn::Sequential(nn::Conv3d(nn::Conv3dOptions(C, h.hidden1, h.kernel).padding(h.kernel / 2).bias(false)),
                       nn::BatchNorm3d(h.hidden1), nn::ReLU(),
                       nn::Conv3d(nn::Conv3dOptions(h.hidden1, h.hidden2, 1).bias(false)), nn::BatchNorm3d(h.hidden2),
                       nn::ReLU(), nn::Conv3d(nn::Conv3dOptions(h.hidden2, kNumOcc3dClasses, 1))));
    density1 = register_module("density1", nn::Linear(C, 2 * C));
    density2 = register_module("density2", nn::Linear(2 * C, 1));
    semantic1 = register_module("semantic1", nn::Linear(C, 2 * C));
    semantic2 = register_module("semantic2", nn::Linear(2 * C, kNumSemantic));
    rgb1 = register_module("rgb1", nn::Linear(C, 2 * C));
    rgb2 = register_module("rgb2", nn::Linear(2 * C, 3));
  }
  image_mean = register_buffer("image_mean", torch::tensor(std::vector<float>(kImageNetMean, kImageNetMean + 3)).view({1, 3, 1, 1}));
  image_std = register_buffer("image_std", torch::tensor(std::vector<float>(kImageNetStd, kImageNetStd + 3)).view({1, 3, 1, 1}));
}

void PreWorldNetImpl::SetRig(const std::vector<CameraSpec>& cameras) {
  if (static_cast<int>(cameras.size()) != config.num_cameras) {
    throw std::invalid_argument("PreWorldNet::SetRig: " + std::to_string(cameras.size()) + " cameras, config '" +
                                config.name + "' expects " + std::to_string(config.num_cameras));
  }
  std::vector<double> key;
  for (const auto& cam : cameras) {
    const auto& K = cam.intrinsics;
    key.insert(key.end(), {K.fx, K.fy, K.cx, K.cy, double(K.width), double(K.height)});
    const auto& m = cam.X_EC.matrix();
    for (int i = 0; i < 12; ++i) key.push_back(m(i % 3, i / 3));
  }
  if (key == rig_key_) return;
  const int stride = image_encoder->stride;
  geometry_ = ComputeLiftGeometry(cameras, config.image_width, config.image_height, config.image_width / stride,
                                  config.image_height / stride, config.view, grid);
  rig_key_ = key;
}

torch::Tensor PreWorldNetImpl::LiftFrame(const torch::Tensor& images, torch::Tensor* depth_out) {
  if (rig_key_.empty()) throw std::logic_error("PreWorldNet::LiftFrame: SetRig was never called");
  const int64_t B = images.size(0), N = images.size(1);
  auto x = (images.reshape({B * N, 3, images.size(3), images.size(4)}) - image_mean) / image_std;
  auto feat = image_encoder->forward(x);
  auto out = depth_net->forward(feat);
  const int64_t D = config.view.num_bins();
  const int64_t h = out.size(2), w = out.size(3);
  auto depth = torch::softmax(out.narrow(1, 0, D), 1).view({B, N, D, h, w});
  auto context = out.narrow(1, D, config.volume.channels).reshape({B, N, config.volume.channels, h, w});
  if (depth_out) *depth_out = depth;
  return LiftToVolume(depth, context, geometry_, grid);
}

torch::Tensor PreWorldNetImpl::EncodeVolume(const torch::Tensor& images, const torch::Tensor& X_hist_cur,
                                            torch::Tensor* depth) {
  const int64_t B = images.size(0), T = images.size(1);
  if (T != 1 + config.history_frames) {
    throw std::invalid_argument("PreWorldNet::EncodeVolume: " + std::to_string(T) + " keyframes, expected 1 + " +
                                std::to_string(config.history_frames));
  }
  // The current keyframe, then the history keyframes in one pass without
  // gradients (BEVDet4D's adjacent frames, as the authors' detector).
  auto current = LiftFrame(images.select(1, 0), depth);
  std::vector<torch::Tensor> history;
  if (T > 1) {
    torch::Tensor vols;
    {
      torch::NoGradGuard no_grad;
      auto flat = images.narrow(1, 1, T - 1).reshape({B * (T - 1), images.size(2), 3, images.size(4), images.size(5)});
      vols = LiftFrame(flat).view({B, T - 1, current.size(1), grid.nx, grid.ny, grid.nz});
    }
    for (int64_t h = 0; h < T - 1; ++h) history.push_back(vols.select(1, h));
  }
  return FuseVolumes(current, history, X_hist_cur);
}

torch::Tensor PreWorldNetImpl::FuseVolumes(const torch::Tensor& current, const std::vector<torch::Tensor>& history,
                                           const torch::Tensor& X_hist_cur) {
  if (static_cast<int>(history.size()) != config.history_frames || X_hist_cur.size(1) != config.history_frames) {
    throw std::invalid_argument("PreWorldNet::FuseVolumes: " + std::to_string(history.size()) +
                                " history volumes, expected " + std::to_string(config.history_frames));
  }
  std::vector<torch::Tensor> parts = {current};
  for (size_t h = 0; h < history.size(); ++h) {
    parts.push_back(AlignVolume(history[h], X_hist_cur.select(1, static_cast<int64_t>(h)), grid));
  }
  auto fused = torch::cat(parts, 1);
  return encoder_resnet3d ? encoder_resnet3d->forward(fused) : encoder3d->forward(fused);
}

torch::Tensor PreWorldNetImpl::EgoFeature(const torch::Tensor& ego_state) {
  auto f = plan_head->forward(ego_state);
  if (!config.forecast.use_ego_state) f = torch::zeros_like(f);
  return f;
}

torch::Tensor PreWorldNetImpl::ForecastStep(const torch::Tensor& volume, const torch::Tensor& ego_feature) {
  auto hdn = ChannelLinear(fusion_volume, volume) + fusion_ego(ego_feature).view({volume.size(0), -1, 1, 1, 1});
  return volume + ChannelLinear(fusion_out, F::softplus(hdn));
}

namespace {
// A Conv3d whose stride equals its kernel (non-overlapping patches, no
// padding) as one matrix product over the patches: the same function as the
// module's forward (trailing voxels that do not fill a patch are dropped), without
// libtorch's slow_conv3d CPU path.
torch::Tensor PatchConv3d(const nn::Conv3d& conv, const torch::Tensor& x) {
  const auto& k = conv->options.kernel_size();
  const int64_t B = x.size(0), C = x.size(1);
  const int64_t kx = k->at(0), ky = k->at(1), kz = k->at(2);
  const int64_t X = x.size(2) / kx, Y = x.size(3) / ky, Z = x.size(4) / kz;
  auto p = x.narrow(2, 0, X * kx).narrow(3, 0, Y * ky).narrow(4, 0, Z * kz);
  p = p.reshape({B, C, X, kx, Y, ky, Z, kz}).permute({0, 2, 4, 6, 1, 3, 5, 7}).reshape({B * X * Y * Z, C * kx * ky * kz});
  const int64_t O = conv->weight.size(0);
  auto y = conv->bias.defined() ? torch::addmm(conv->bias, p, conv->weight.view({O, -1}).t())
                                : torch::mm(p, conv->weight.view({O, -1}).t());
  return y.view({B, X, Y, Z, O}).permute({0, 4, 1, 2, 3});
}
}  // namespace

torch::Tensor PreWorldNetImpl::TrajectoryOffset(const torch::Tensor& volume, const torch::Tensor& ego_feature,
                                                const torch::Tensor& ego_state) {
  torch::Tensor y = volume;
  for (const auto& m : traj_convs->children()) y = PatchConv3d(nn::Conv3d(std::dynamic_pointer_cast<nn::Conv3dImpl>(m)), y);
  auto pooled = y.mean({2, 3, 4});
  auto fused = ego_feature + ego_fusion_head->forward(torch::cat({ego_feature, pooled}, 1));
  auto offset = traj_head->forward(fused);
  if (config.trajectory.prior == "constant-velocity") offset = offset + TrajectoryPriorStep(ego_state);
  return offset;
}

torch::Tensor PreWorldNetImpl::TrajectoryPriorStep(const torch::Tensor& ego_state) const {
  if (config.trajectory.prior != "constant-velocity") return torch::zeros({ego_state.size(0), 2});
  return ego_state.narrow(1, 12, 2) * kKeyframeDt_s;  // row 4 = (vx, vy, yaw rate) at t
}

std::vector<torch::Tensor> PreWorldNetImpl::TrajectoryParameters() const {
  std::vector<torch::Tensor> p;
  for (const auto* m : {&traj_convs, &ego_fusion_head, &traj_head}) {
    for (const auto& t : (*m)->parameters()) p.push_back(t);
  }
  return p;
}

std::vector<torch::Tensor> PreWorldNetImpl::ForecastParameters() const {
  std::vector<torch::Tensor> p;
  for (const auto* m : {&fusion_volume, &fusion_ego, &fusion_out}) {
    for (const auto& t : (*m)->parameters()) p.push_back(t);
  }
  return p;
}

void PreWorldNetImpl::ZeroForecastOutput() {
  torch::NoGradGuard no_grad;
  fusion_out->weight.zero_();
  fusion_out->bias.zero_();
}

void PreWorldNetImpl::ZeroTrajectoryOutput() {
  torch::NoGradGuard no_grad;
  auto last = std::dynamic_pointer_cast<nn::LinearImpl>(traj_head->children().back());
  last->weight.zero_();
  last->bias.zero_();
}

torch::Tensor PreWorldNetImpl::OccupancyLogits(const torch::Tensor& volume) {
  if (occ_bev) return occ_bev->forward(volume);
  if (config.occ_head.kernel != 1) return occ_head->forward(volume);
  // All convolutions are 1x1x1: per-voxel products (patches of one voxel).
  torch::Tensor y = volume;
  for (const auto& m : occ_head->children()) {
    if (auto conv = std::dynamic_pointer_cast<nn::Conv3dImpl>(m)) y = PatchConv3d(nn::Conv3d(conv), y);
    else if (auto bn = std::dynamic_pointer_cast<nn::BatchNorm3dImpl>(m)) y = bn->forward(y);
    else y = torch::relu(y);
  }
  return y;
}

namespace {
// The margin argmax over K class rows of D cells (class k's row at
// src + k * class_stride) into arg: an object class must beat free's logit
// plus the margin; ties to the first class, as torch::argmax. Free is the
// last class, so the running best may hold its biased logit. Written as
// selects on 32-bit lanes so that the compiler vectorises it.
static_assert(kFreeLabel == kNumOcc3dClasses - 1, "free is the last class");
void MarginArgmaxRow(const float* __restrict src, int64_t class_stride, int64_t K, int64_t D, float margin,
                     float* __restrict best, int32_t* __restrict arg) {
  std::copy(src, src + D, best);
  std::fill(arg, arg + D, 0);
  for (int64_t k = 1; k < K; ++k) {
    const float* __restrict r = src + k * class_stride;
    const float bias = k == kFreeLabel ? margin : 0.0f;
    const int32_t kk = static_cast<int32_t>(k);
    for (int64_t d = 0; d < D; ++d) {
      const float v = r[d] + bias, b = best[d];
      const int32_t take = -static_cast<int32_t>(v > b);  // all ones when class k leads
      best[d] = v > b ? v : b;
      arg[d] = (kk & take) | (arg[d] & ~take);
    }
  }
}
}  // namespace

torch::Tensor PreWorldNetImpl::OccupancyLabels(const torch::Tensor& volume) {
  if (volume.size(0) != 1) throw std::invalid_argument("OccupancyLabels: one volume at a time");
  const float margin = static_cast<float>(config.occ_head.free_logit_margin);
  if (occ_bev) {
    // Channel-to-height head: the last 1x1 convolution a tile of BEV cells at a time.
    const torch::Tensor hidden = occ_bev->Hidden(volume)[0].to(torch::kFloat32).contiguous();  // [H, X, Y]
    const nn::Conv2d last = occ_bev->Last();
    const int64_t K = occ_bev->outputs, nz = occ_bev->out_nz, H = hidden.size(0);
    const int64_t XY = hidden.size(1) * hidden.size(2), O = K * nz;
    const torch::Tensor W = last->weight.view({O, H}), bias = last->bias.view({O, 1});
    const torch::Tensor cells = hidden.view({H, XY});
    constexpr int64_t kTile = 256;  // 288 x 256 logits: 295 kB
    torch::Tensor buf = torch::empty({O * kTile}, torch::kFloat32);
    auto out = torch::empty({hidden.size(1), hidden.size(2), nz}, torch::kUInt8);
    uint8_t* dst = out.data_ptr<uint8_t>();
    std::vector<float> best(kTile);
    std::vector<int32_t> arg(kTile);
    for (int64_t c0 = 0; c0 < XY; c0 += kTile) {
      const int64_t n = std::min(kTile, XY - c0);
      torch::Tensor tile = buf.narrow(0, 0, O * n).view({O, n});  // row k * nz + z
      torch::addmm_out(tile, bias, W, cells.narrow(1, c0, n));
      const float* src = tile.data_ptr<float>();
      for (int64_t z = 0; z < nz; ++z) {
        MarginArgmaxRow(src + z * n, nz * n, K, n, margin, best.data(), arg.data());
        for (int64_t c = 0; c < n; ++c) dst[(c0 + c) * nz + z] = arg[c];
      }
    }
    return out;
  }
  // Per-voxel head: logits [K, X, Y, Z], a row of Z cells per (x, y).
  const torch::Tensor logits = OccupancyLogits(volume)[0].to(torch::kFloat32).contiguous();
  const int64_t K = logits.size(0), X = logits.size(1), Y = logits.size(2), Z = logits.size(3);
  auto out = torch::empty({X, Y, Z}, torch::kUInt8);
  const float* src = logits.data_ptr<float>();
  uint8_t* dst = out.data_ptr<uint8_t>();
  std::vector<float> best(static_cast<size_t>(Z));
  std::vector<int32_t> arg(static_cast<size_t>(Z));
  for (int64_t row = 0; row < X * Y; ++row) {
    MarginArgmaxRow(src + row * Z, X * Y * Z, K, Z, margin, best.data(), arg.data());
    std::copy(arg.begin(), arg.end(), dst + row * Z);
  }
  return out;
}

torch::Tensor PreWorldNetImpl::Fields(const torch::Tensor& volume) {
  if (fields_bev) {
    auto f = fields_bev->forward(volume);
    return torch::cat({F::softplus(f.narrow(1, 0, 1)), f.narrow(1, 1, kNumFields - 1)}, 1);
  }
  auto density = F::softplus(ChannelLinear(density2, F::softplus(ChannelLinear(density1, volume))));
  auto semantic = ChannelLinear(semantic2, F::softplus(ChannelLinear(semantic1, volume)));
  auto rgb = ChannelLinear(rgb2, F::softplus(ChannelLinear(rgb1, volume)));
  return torch::cat({density, semantic, rgb}, 1);
}

torch::Tensor MarginArgmax(const torch::Tensor& logits, double free_logit_margin) {
  if (free_logit_margin == 0.0) return logits.argmax(0);
  auto biased = logits.clone();
  biased[kFreeLabel] += free_logit_margin;
  return biased.argmax(0);
}

torch::Tensor SelfSupervisedOccupancy(const torch::Tensor& fields, double density_threshold) {
  auto density = fields.select(1, 0);
  auto semantic = fields.narrow(1, 1, kNumSemantic).argmax(1);
  return torch::where(density >= density_threshold, semantic, torch::full_like(semantic, kFreeLabel));
}

int64_t CountParameters(const nn::Module& module) {
  int64_t n = 0;
  for (const auto& p : module.parameters()) n += p.numel();
  return n;
}

}  // namespace occloop::model
