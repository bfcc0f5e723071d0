// All OSMesa / OpenGL code of occloop (CONVENTIONS.md: abstract scene, then GL).
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>

#include "core/log.h"
#include "render/rasteriser.h"

namespace occloop {
namespace {

// ---- The process's one OSMesa context ----
struct GlContext {
  OSMesaContext ctx = nullptr;
  std::vector<unsigned char> dummy = std::vector<unsigned char>(4 * 4 * 4);
  std::mutex mutex;
  std::string info;
};

GlContext& Context() {
  static GlContext* g = [] {
    auto* c = new GlContext();  // intentionally leaked: lives for the process
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 0,
                           OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                           OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    c->ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    return c;
  }();
  if (!g->ctx) throw std::runtime_error("OSMesa: cannot create an OpenGL 3.3 core context (is libosmesa6 llvmpipe installed?)");
  return *g;
}

void MakeCurrent(GlContext& c) {
  if (!OSMesaMakeCurrent(c.ctx, c.dummy.data(), GL_UNSIGNED_BYTE, 4, 4)) {
    throw std::runtime_error("OSMesa: OSMesaMakeCurrent failed");
  }
}

const char* kVertexShader = R"GLSL(
#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_color;
uniform mat4 u_M_SU;      // object to scene
uniform mat3 u_N_SU;      // normal matrix
uniform mat4 u_X_CS;      // scene to camera (OpenCV)
uniform mat4 u_P;         // camera to clip
uniform vec3 u_tint;
out vec3 v_normal_S;
out vec3 v_color;
out float v_z_C;
void main() {
  vec4 p_S = u_M_SU * vec4(a_position, 1.0);
  vec4 p_C = u_X_CS * p_S;
  v_z_C = p_C.z;
  v_normal_S = u_N_SU * a_normal;
  v_color = a_color.a > 0.5 ? u_tint : a_color.rgb;
  gl_Position = u_P * p_C;
}
)GLSL";

const char* kFragmentShader = R"GLSL(
#version 330 core
in vec3 v_normal_S;
in vec3 v_color;
in float v_z_C;
uniform vec3 u_sun_S;
uniform float u_ambient;
uniform uint u_class;
layout(location = 0) out vec4 o_rgb;
layout(location = 1) out float o_depth;
layout(location = 2) out uint o_class;
void main() {
  vec3 n = normalize(v_normal_S);
  float diffuse = max(dot(n, u_sun_S), 0.0);
  float sky = 0.5 + 0.5 * n.z;
  vec3 lit = v_color * (u_ambient * (0.75 + 0.25 * sky) + (1.0 - u_ambient) * diffuse);
  o_rgb = vec4(clamp(lit, 0.0, 1.0), 1.0);
  o_depth = v_z_C;
  o_class = u_class;
}
)GLSL";

GLuint Compile(GLenum type, const char* src) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof(log), nullptr, log);
    throw std::runtime_error(std::string("OSMesa: shader compilation failed: ") + log);
  }
  return s;
}

struct DrawChunk {
  GLint base_vertex = 0;
  size_t first_index = 0;
  GLsizei count = 0;
  Vec3 lo, hi;   // bounds (object frame)
  uint8_t cls = 0;
};

// A plane n . p + d >= 0 inside.
struct Plane {
  Vec3 n;
  double d;
};

bool AabbOutside(const std::array<Plane, 6>& planes, const Vec3& lo, const Vec3& hi) {
  for (const Plane& p : planes) {
    const Vec3 v(p.n.x() >= 0 ? hi.x() : lo.x(), p.n.y() >= 0 ? hi.y() : lo.y(), p.n.z() >= 0 ? hi.z() : lo.z());
    if (p.n.dot(v) + p.d < 0) return true;
  }
  return false;
}

}  // namespace

class Rasteriser::Impl {
 public:
  explicit Impl(const RasteriserConfig& config) : config_(config) {
    GlContext& c = Context();
    std::lock_guard<std::mutex> lock(c.mutex);
    MakeCurrent(c);
    info_ = std::string(reinterpret_cast<const char*>(glGetString(GL_VERSION))) + " " +
            reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const GLuint vs = Compile(GL_VERTEX_SHADER, kVertexShader), fs = Compile(GL_FRAGMENT_SHADER, kFragmentShader);
    program_ = glCreateProgram();
    glAttachShader(program_, vs);
    glAttachShader(program_, fs);
    glLinkProgram(program_);
    GLint ok = 0;
    glGetProgramiv(program_, GL_LINK_STATUS, &ok);
    if (!ok) throw std::runtime_error("OSMesa: shader program link failed");
    glDeleteShader(vs);
    glDeleteShader(fs);
    for (const char* name : {"u_M_SU", "u_N_SU", "u_X_CS", "u_P", "u_tint", "u_sun_S", "u_ambient", "u_class"}) {
      loc_[name] = glGetUniformLocation(program_, name);
    }
    glGenVertexArrays(1, &vao_);
    glGenBuffers(1, &vbo_);
    glGenBuffers(1, &ebo_);
  }

  ~Impl() {
    GlContext& c = Context();
    std::lock_guard<std::mutex> lock(c.mutex);
    MakeCurrent(c);
    DeleteTargets();
    glDeleteBuffers(1, &vbo_);
    glDeleteBuffers(1, &ebo_);
    glDeleteVertexArrays(1, &vao_);
    glDeleteProgram(program_);
  }

  // Uploads templates and static tiles when the scene (or its static part) changes.
  void Upload(const RenderScene& scene) {
    if (uploaded_version_ == scene.static_version()) return;
    std::vector<MeshVertex> vertices;
    std::vector<uint32_t> indices;
    auto add_mesh = [&](const Mesh& m, uint8_t cls) {
      DrawChunk c;
      c.base_vertex = static_cast<GLint>(vertices.size());
      c.first_index = indices.size();
      c.count = static_cast<GLsizei>(m.indices.size());
      c.lo = m.bounds_min;
      c.hi = m.bounds_max;
      c.cls = cls;
      vertices.insert(vertices.end(), m.vertices.begin(), m.vertices.end());
      indices.insert(indices.end(), m.indices.begin(), m.indices.end());
      return c;
    };
    template_chunks_.clear();
    for (const auto& t : scene.templates()) template_chunks_[t.get()] = add_mesh(t->mesh, static_cast<uint8_t>(t->cls));
    static_chunks_.clear();
    const double tile = config_.static_tile_m;
    for (const ClassLayer& layer : scene.static_layers()) {
      // Group the layer's parts by tile of their first vertex; parts larger
      // than a tile (the terrain plane, long buildings) get a chunk of their own.
      std::map<std::pair<long, long>, std::vector<Part>> tiles;
      std::vector<Part> big;
      for (const Part& p : layer.parts) {
        double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
        for (const Vec2& v : p.bottom) { x0 = std::min(x0, v.x()); y0 = std::min(y0, v.y()); x1 = std::max(x1, v.x()); y1 = std::max(y1, v.y()); }
        if (x1 - x0 > tile || y1 - y0 > tile) {
          big.push_back(p);
          continue;
        }
        tiles[{static_cast<long>(std::floor(0.5 * (x0 + x1) / tile)), static_cast<long>(std::floor(0.5 * (y0 + y1) / tile))}].push_back(p);
      }
      for (const Part& p : big) {
        const Mesh m = MeshFromParts({p});
        if (!m.indices.empty()) static_chunks_.push_back(add_mesh(m, static_cast<uint8_t>(layer.cls)));
      }
      for (const auto& [key, parts] : tiles) {
        const Mesh m = MeshFromParts(parts);
        if (!m.indices.empty()) static_chunks_.push_back(add_mesh(m, static_cast<uint8_t>(layer.cls)));
      }
    }
    glBindVertexArray(vao_);
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(MeshVertex)), vertices.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(uint32_t)), indices.data(), GL_STATIC_DRAW);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(MeshVertex), reinterpret_cast<void*>(offsetof(MeshVertex, position)));
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(MeshVertex), reinterpret_cast<void*>(offsetof(MeshVertex, normal)));
    glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(MeshVertex), reinterpret_cast<void*>(offsetof(MeshVertex, color)));
    for (GLuint i = 0; i < 3; ++i) glEnableVertexAttribArray(i);
    uploaded_version_ = scene.static_version();
    Log().debug("Rasteriser: uploaded {} vertices, {} triangles, {} static chunks", vertices.size(), indices.size() / 3,
                static_chunks_.size());
  }

  void EnsureTargets(int w, int h) {
    if (w == width_ && h == height_ && fbo_ != 0) return;
    DeleteTargets();
    width_ = w;
    height_ = h;
    glGenFramebuffers(1, &fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glGenRenderbuffers(4, rb_);
    const GLenum formats[4] = {GL_RGBA8, GL_R32F, GL_R8UI, GL_DEPTH_COMPONENT24};
    const GLenum attach[4] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2, GL_DEPTH_ATTACHMENT};
    for (int i = 0; i < 4; ++i) {
      glBindRenderbuffer(GL_RENDERBUFFER, rb_[i]);
      glRenderbufferStorage(GL_RENDERBUFFER, formats[i], w, h);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, attach[i], GL_RENDERBUFFER, rb_[i]);
    }
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
      throw std::runtime_error("OSMesa: framebuffer incomplete (status " + std::to_string(status) + ") at " +
                               std::to_string(w) + "x" + std::to_string(h));
    }
    // RGB only: the depth and class attachments stay unwritten (GL_NONE).
    const GLenum bufs[3] = {GL_COLOR_ATTACHMENT0, config_.rgb_only ? static_cast<GLenum>(GL_NONE) : static_cast<GLenum>(GL_COLOR_ATTACHMENT1),
                            config_.rgb_only ? static_cast<GLenum>(GL_NONE) : static_cast<GLenum>(GL_COLOR_ATTACHMENT2)};
    glDrawBuffers(3, bufs);
  }

  void DeleteTargets() {
    if (fbo_) {
      glDeleteFramebuffers(1, &fbo_);
      glDeleteRenderbuffers(4, rb_);
      fbo_ = 0;
      width_ = height_ = 0;
    }
  }

  void SetCommonState(int w, int h) {
    EnsureTargets(w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glViewport(0, 0, w, h);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glDisable(GL_DITHER);
    glDisable(GL_MULTISAMPLE);
    glUseProgram(program_);
    glBindVertexArray(vao_);
    const GLfloat sky[4] = {0.62f, 0.74f, 0.88f, 1.0f};
    const GLfloat zero[4] = {0, 0, 0, 0};
    const GLuint free_id[4] = {kFreeLabel, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 0, sky);
    if (!config_.rgb_only) {
      glClearBufferfv(GL_COLOR, 1, zero);
      glClearBufferuiv(GL_COLOR, 2, free_id);
    }
    glClearDepth(1.0);
    glClear(GL_DEPTH_BUFFER_BIT);
  }

  void RenderCamera(const RenderScene& scene, const CameraSpec& cam, const Pose2& X_SE, CameraImages* out_ptr) {
    CameraImages& out = *out_ptr;
    const PinholeIntrinsics& K = cam.intrinsics;
    if (K.width <= 0 || K.height <= 0) {
      throw std::invalid_argument("Rasteriser: camera " + cam.name + " has size " + std::to_string(K.width) + "x" +
                                  std::to_string(K.height));
    }
    const int w = K.width, h = K.height;
    SetCommonState(w, h);
    // Camera pose in the scene frame and the OpenCV projection (see header).
    const Isometry3 X_SC = X_SE.ToIsometry3() * cam.X_EC;
    const Isometry3 X_CS = X_SC.inverse();
    const double n = config_.near_m, f = config_.far_m;
    Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
    P(0, 0) = 2.0 * K.fx / w;
    P(0, 2) = (2.0 * K.cx + 1.0) / w - 1.0;
    P(1, 1) = -2.0 * K.fy / h;
    P(1, 2) = 1.0 - (2.0 * K.cy + 1.0) / h;
    P(2, 2) = (f + n) / (f - n);
    P(2, 3) = -2.0 * f * n / (f - n);
    P(3, 2) = 1.0;
    // Frustum planes in the scene frame, from the clip matrix rows.
    const Eigen::Matrix4d C = P * X_CS.matrix();
    std::array<Plane, 6> planes;
    const Eigen::RowVector4d r0 = C.row(0), r1 = C.row(1), r2 = C.row(2), r3 = C.row(3);
    const Eigen::RowVector4d rows[6] = {r3 + r0, r3 - r0, r3 + r1, r3 - r1, r3 + r2, r3 - r2};
    for (int i = 0; i < 6; ++i) planes[i] = {Vec3(rows[i](0), rows[i](1), rows[i](2)), rows[i](3)};

    const Eigen::Matrix4f X_CS_f = X_CS.matrix().cast<float>();
    const Eigen::Matrix4f P_f = P.cast<float>();
    glUniformMatrix4fv(loc_["u_X_CS"], 1, GL_FALSE, X_CS_f.data());
    glUniformMatrix4fv(loc_["u_P"], 1, GL_FALSE, P_f.data());
    const Vec3 sun = config_.sun_dir_W.normalized();
    glUniform3f(loc_["u_sun_S"], static_cast<float>(sun.x()), static_cast<float>(sun.y()), static_cast<float>(sun.z()));
    glUniform1f(loc_["u_ambient"], static_cast<float>(config_.ambient));

    out.camera_name = cam.name;
    out.drawn_objects = out.culled_objects = 0;
    out.intrinsics = K;
    out.X_EC = cam.X_EC;
    out.width = w;
    out.height = h;
    // Static chunks (identity model matrix).
    const Eigen::Matrix4f I4 = Eigen::Matrix4f::Identity();
    const Eigen::Matrix3f I3 = Eigen::Matrix3f::Identity();
    glUniformMatrix4fv(loc_["u_M_SU"], 1, GL_FALSE, I4.data());
    glUniformMatrix3fv(loc_["u_N_SU"], 1, GL_FALSE, I3.data());
    glUniform3f(loc_["u_tint"], 1, 1, 1);
    for (const DrawChunk& c : static_chunks_) {
      if (AabbOutside(planes, c.lo, c.hi)) {
        ++out.culled_objects;
        continue;
      }
      ++out.drawn_objects;
      glUniform1ui(loc_["u_class"], c.cls);
      glDrawElementsBaseVertex(GL_TRIANGLES, c.count, GL_UNSIGNED_INT,
                               reinterpret_cast<void*>(c.first_index * sizeof(uint32_t)), c.base_vertex);
    }
    // Instances.
    for (const Instance& inst : scene.instances()) {
      const Box& b = inst.box_S;
      const double r = 0.5 * std::sqrt(b.length * b.length + b.width * b.width + b.height * b.height);
      const Vec3 c = b.center;
      if (AabbOutside(planes, c - Vec3::Constant(r), c + Vec3::Constant(r))) {
        ++out.culled_objects;
        continue;
      }
      ++out.drawn_objects;
      const DrawChunk& chunk = template_chunks_.at(inst.templ);
      const Eigen::Matrix4f M = inst.M_SU();
      const Eigen::Matrix3f N = M.block<3, 3>(0, 0).inverse().transpose();
      glUniformMatrix4fv(loc_["u_M_SU"], 1, GL_FALSE, M.data());
      glUniformMatrix3fv(loc_["u_N_SU"], 1, GL_FALSE, N.data());
      glUniform3f(loc_["u_tint"], inst.color[0] / 255.0f, inst.color[1] / 255.0f, inst.color[2] / 255.0f);
      glUniform1ui(loc_["u_class"], static_cast<GLuint>(inst.cls));
      glDrawElementsBaseVertex(GL_TRIANGLES, chunk.count, GL_UNSIGNED_INT,
                               reinterpret_cast<void*>(chunk.first_index * sizeof(uint32_t)), chunk.base_vertex);
    }
    ReadBack(&out);
  }

  void ReadBack(CameraImages* out) {
    const int w = out->width, h = out->height;
    const size_t n = static_cast<size_t>(w) * h;
    // RGBA is llvmpipe's native layout (a plain copy); RGB is repacked below.
    rgba_.resize(n * 4);
    sem_.resize(n);
    depth_.resize(n);
    std::vector<uint8_t>& rgba = rgba_;
    std::vector<uint8_t>& sem = sem_;
    std::vector<float>& depth = depth_;
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    if (!config_.rgb_only) {
      glReadBuffer(GL_COLOR_ATTACHMENT1);
      glReadPixels(0, 0, w, h, GL_RED, GL_FLOAT, depth.data());
      glReadBuffer(GL_COLOR_ATTACHMENT2);
      glReadPixels(0, 0, w, h, GL_RED_INTEGER, GL_UNSIGNED_BYTE, sem.data());
    }
    const GLenum err = glGetError();
    if (err != GL_NO_ERROR) throw std::runtime_error("OSMesa: GL error " + std::to_string(err) + " while rendering " + out->camera_name);
    // GL rows run bottom-up; images are top row first.
    out->rgb.resize(n * 3);
    out->depth_m.resize(config_.rgb_only ? 0 : n);
    out->semantic.resize(config_.rgb_only ? 0 : n);
    for (int row = 0; row < h; ++row) {
      const size_t src = static_cast<size_t>(h - 1 - row) * w, dst = static_cast<size_t>(row) * w;
      const uint8_t* in = &rgba[src * 4];
      uint8_t* o = &out->rgb[dst * 3];
      for (int x = 0; x < w; ++x) {
        o[3 * x] = in[4 * x];
        o[3 * x + 1] = in[4 * x + 1];
        o[3 * x + 2] = in[4 * x + 2];
      }
      if (config_.rgb_only) continue;
      std::copy_n(depth.begin() + src, w, out->depth_m.begin() + dst);
      std::copy_n(sem.begin() + src, w, out->semantic.begin() + dst);
    }
  }

  double MeasureFillRate(int w, int h, int repeats) {
    SetCommonState(w, h);
    // A full-screen quad at camera z = 10 m through the same shader.
    const float quad[4][10] = {{-1, -1, 0.5f, 0, 0, -1, 0, 0, 0, 0}, {1, -1, 0.5f, 0, 0, -1, 0, 0, 0, 0},
                               {1, 1, 0.5f, 0, 0, -1, 0, 0, 0, 0},   {-1, 1, 0.5f, 0, 0, -1, 0, 0, 0, 0}};
    std::vector<MeshVertex> v(4);
    for (int i = 0; i < 4; ++i) {
      for (int k = 0; k < 3; ++k) v[i].position[k] = quad[i][k];
      v[i].normal[0] = 0; v[i].normal[1] = 0; v[i].normal[2] = -1;
      v[i].color[0] = 120; v[i].color[1] = 130; v[i].color[2] = 140; v[i].color[3] = 0;
    }
    const uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    GLuint vao, vbo, ebo;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glGenBuffers(1, &ebo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, sizeof(MeshVertex) * 4, v.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof(idx), idx, GL_STATIC_DRAW);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(MeshVertex), reinterpret_cast<void*>(offsetof(MeshVertex, position)));
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(MeshVertex), reinterpret_cast<void*>(offsetof(MeshVertex, normal)));
    glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(MeshVertex), reinterpret_cast<void*>(offsetof(MeshVertex, color)));
    for (GLuint i = 0; i < 3; ++i) glEnableVertexAttribArray(i);
    // Identity transforms: the quad is given in clip space with w = 1.
    const Eigen::Matrix4f I4 = Eigen::Matrix4f::Identity();
    const Eigen::Matrix3f I3 = Eigen::Matrix3f::Identity();
    for (const char* m : {"u_M_SU", "u_X_CS", "u_P"}) glUniformMatrix4fv(loc_[m], 1, GL_FALSE, I4.data());
    glUniformMatrix3fv(loc_["u_N_SU"], 1, GL_FALSE, I3.data());
    glUniform1ui(loc_["u_class"], 11);
    glFinish();
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < repeats; ++r) {
      glClear(GL_DEPTH_BUFFER_BIT);
      glDrawElements(GL_TRIANGLES, 6, GL_UNSIGNED_INT, nullptr);
      glFinish();
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    glDeleteBuffers(1, &vbo);
    glDeleteBuffers(1, &ebo);
    glDeleteVertexArrays(1, &vao);
    return static_cast<double>(w) * h * repeats / std::max(s, 1e-9);
  }

  const std::string& info() const { return info_; }

 private:
  RasteriserConfig config_;
  std::string info_;
  GLuint program_ = 0, vao_ = 0, vbo_ = 0, ebo_ = 0;
  GLuint fbo_ = 0, rb_[4] = {0, 0, 0, 0};
  int width_ = 0, height_ = 0;
  std::map<std::string, GLint> loc_;
  std::vector<uint8_t> rgba_, sem_;
  std::vector<float> depth_;
  std::map<const InstanceTemplate*, DrawChunk> template_chunks_;
  std::vector<DrawChunk> static_chunks_;
  uint64_t uploaded_version_ = 0;
};

Rasteriser::Rasteriser(const RasteriserConfig& config) : impl_(std::make_unique<Impl>(config)) {}
Rasteriser::~Rasteriser() = default;

std::vector<CameraImages> Rasteriser::Render(const RenderScene& scene, const CameraRig& rig) {
  GlContext& c = Context();
  std::lock_guard<std::mutex> lock(c.mutex);
  MakeCurrent(c);
  impl_->Upload(scene);
  std::vector<CameraImages> out(rig.cameras.size());
  for (size_t i = 0; i < rig.cameras.size(); ++i) impl_->RenderCamera(scene, rig.cameras[i], scene.X_SE(), &out[i]);
  return out;
}

void Rasteriser::Render(const RenderScene& scene, const CameraRig& rig, std::vector<CameraImages>* views) {
  GlContext& c = Context();
  std::lock_guard<std::mutex> lock(c.mutex);
  MakeCurrent(c);
  impl_->Upload(scene);
  views->resize(rig.cameras.size());
  for (size_t i = 0; i < rig.cameras.size(); ++i) impl_->RenderCamera(scene, rig.cameras[i], scene.X_SE(), &(*views)[i]);
}

CameraImages Rasteriser::RenderCamera(const RenderScene& scene, const CameraSpec& camera, const Pose2& X_SE) {
  GlContext& c = Context();
  std::lock_guard<std::mutex> lock(c.mutex);
  MakeCurrent(c);
  impl_->Upload(scene);
  CameraImages out;
  impl_->RenderCamera(scene, camera, X_SE, &out);
  return out;
}

double Rasteriser::MeasureFillRate(int width, int height, int repeats) {
  GlContext& c = Context();
  std::lock_guard<std::mutex> lock(c.mutex);
  MakeCurrent(c);
  return impl_->MeasureFillRate(width, height, repeats);
}

std::string Rasteriser::RendererInfo() const { return impl_->info(); }

}  // namespace occloop
