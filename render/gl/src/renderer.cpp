#include "facelight/render/renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>

#include "facelight/render/sh.hpp"
#include "facelight/render/sh_filter.hpp"
#include "facelight/render/sh_rotation.hpp"
#include "facelight/render/texture.hpp"
#include "facelight/render/tonemap_glsl.hpp"
#include "gl_objects.hpp"
#include "shaders.hpp"

namespace facelight::gl {

using detail::Buffer;
using detail::Program;
using detail::Texture;
using detail::VertexArray;

namespace {

constexpr int kTexelsPerChannelMax = 21;  // ceil(81 / 4)
constexpr int kTransferTexWidth = 4096;

Eigen::Matrix4f toF(const Eigen::Matrix4d& m) { return m.cast<float>(); }

double luminance(const Vec3& c) { return 0.2126 * c.x() + 0.7152 * c.y() + 0.0722 * c.z(); }

/// Orthographic light camera looking along −sunDir at a sphere (centre, radius), reaching `reach` metres past it.
Eigen::Matrix4d sunViewProj(const Vec3& sunDir, const Vec3& centre, double radius, double reach) {
  const Vec3 eye = centre + sunDir * (radius + 1.0);
  const Vec3 f = -sunDir;
  Vec3 up = std::fabs(f.z()) < 0.99 ? Vec3(0, 0, 1) : Vec3(0, 1, 0);
  const Vec3 r = f.cross(up).normalized();
  const Vec3 u = r.cross(f);
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  view.block<1, 3>(0, 0) = r.transpose();
  view.block<1, 3>(1, 0) = u.transpose();
  view.block<1, 3>(2, 0) = -f.transpose();
  view(0, 3) = -r.dot(eye);
  view(1, 3) = -u.dot(eye);
  view(2, 3) = f.dot(eye);
  const double n = 0.01, fa = 2.0 * radius + 1.0 + reach;
  Eigen::Matrix4d ortho = Eigen::Matrix4d::Identity();
  ortho(0, 0) = 1.0 / radius;
  ortho(1, 1) = 1.0 / radius;
  ortho(2, 2) = -2.0 / (fa - n);
  ortho(2, 3) = -(fa + n) / (fa - n);
  return ortho * view;
}

GLint loc(const Program& p, const char* name) { return glGetUniformLocation(p.get(), name); }

}  // namespace

struct GpuObject {
  VertexArray vao;
  Buffer vbo, ibo;
  Texture transfer;
  GLsizei indexCount = 0;
  std::size_t vertexCount = 0;
  int maxBand = 0;
  int channels = 1;
  int texelsPerChannel = 1;
  Vec3f albedo;
  // A scan's albedo per fragment (usesSurfaceAlbedo): 0 uniform, 1 vertex colours, 2 texture.
  bool surfaceAlbedo = false;
  int albedoSource = 0;
  bool skyTimesAlbedo = false;  ///< the transfer left the receiver's albedo out: the fragment multiplies it
  Texture albedoTex;
  mesh::Bounds bounds;
  Iso3 T_world_object = Iso3::Identity();
  bool visible = true;
  // Lighting rotated into the object frame, reused while the pose, the light and the band do not change.
  sh::CoeffsRgb lighting;
  Mat3 cachedRotation = Mat3::Zero();
  std::uint64_t cachedLightGeneration = ~std::uint64_t{0};
  int cachedBand = -2;
  prt::PrtAsset asset;  // kept for tone-mapping estimates and the CPU twin
};

struct Renderer::Impl {
  int width = 0, height = 0;
  RendererOptions options;
  Program background, object, lambert, ground, depth, feedback;
  Program objectAlbedo, lambertAlbedo;  // SURFACE_ALBEDO: a scan's texture or vertex colours
  // Multisampling (options.samples > 1): the main pass's framebuffer, made for the target's colour format.
  int samples = 1;
  detail::Framebuffer msaaFbo;
  detail::Renderbuffer msaaColour, msaaDepth;
  GLenum msaaFormat = GL_NONE;
  VertexArray emptyVao;
  Texture bgTex0, bgTex1;
  int bgFormat = 0;
  Vec3 bgColour{0.5, 0.5, 0.5};
  Eigen::Vector2i bgSize{1, 1};
  detail::Framebuffer shadowFbo;
  Texture shadowMap;
  VertexArray groundVao;
  Buffer groundVbo;
  std::vector<GpuObject> objects;
  Camera camera;
  SceneLight light;
  std::uint64_t lightGeneration = 0;
  ToneMapping tone;
  bool dirty = true;
  // What the shadow map holds: the sun direction and every caster's visibility and world pose it was rendered for,
  // and its light view-projection (empty: nothing valid in it).
  struct ShadowKey {
    Vec3 sunDirection;
    std::vector<std::pair<bool, Eigen::Matrix4d>> casters;
    bool operator==(const ShadowKey&) const = default;
  };
  std::optional<ShadowKey> shadowKey;
  Eigen::Matrix4d shadowViewProj = Eigen::Matrix4d::Identity();
};

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::~Renderer() = default;
int Renderer::samples() const { return impl_->samples; }

bool usesSurfaceAlbedo(const prt::PrtAsset& a) {
  const bool textured = !a.texture.empty() && !a.mesh.uvs.empty();
  return textured || !a.mesh.colours.empty() || (a.transfer.channels == 3 && !a.transfer.receiverAlbedoIncluded);
}

Result<std::unique_ptr<Renderer>> Renderer::create(int width, int height, const RendererOptions& o) {
  if (width <= 0 || height <= 0) return makeError("renderer: bad framebuffer size");
  if (o.shadowMapSize < 16 || o.shadowMapSize > 8192)
    return makeError("renderer: shadowMapSize " + std::to_string(o.shadowMapSize) + " outside 16..8192");
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  if (version == nullptr) return makeError("renderer: no current GL context (call Output::beginFrame() first)");
  if (std::strstr(version, "OpenGL ES 3") == nullptr)
    return makeError(std::string("renderer: needs OpenGL ES 3, the context is '") + version + "'");
  auto impl = std::make_unique<Impl>();
  impl->width = width;
  impl->height = height;
  impl->options = o;
  impl->options.maxBand = std::clamp(o.maxBand, 0, kMaxRenderBand);
  const std::string h = shaders::kHeader;
  const std::string lambertDefine = "#define LAMBERT 1\n";
  const std::string albedoDefine = "#define SURFACE_ALBEDO 1\n";
  const std::string tonemapGlsl(tonemap::kReinhardGlslFunction);
  const char* varyings[] = {"v_sky"};
  struct Spec {
    Program* out;
    const char* name;
    std::string vs, fs;
    bool feedback;
  };
  const Spec specs[] = {
      {&impl->background, "background", h + shaders::kBackgroundVs, h + shaders::kBackgroundFs, false},
      {&impl->object, "object", h + shaders::kObjectVs, h + shaders::kSunVisibility + tonemapGlsl + shaders::kObjectFs,
       false},
      {&impl->lambert, "lambert", h + lambertDefine + shaders::kObjectVs,
       h + shaders::kSunVisibility + tonemapGlsl + shaders::kObjectFs, false},
      {&impl->objectAlbedo, "object (surface albedo)", h + albedoDefine + shaders::kObjectVs,
       h + albedoDefine + shaders::kSunVisibility + tonemapGlsl + shaders::kObjectFs, false},
      {&impl->lambertAlbedo, "lambert (surface albedo)", h + lambertDefine + albedoDefine + shaders::kObjectVs,
       h + albedoDefine + shaders::kSunVisibility + tonemapGlsl + shaders::kObjectFs, false},
      {&impl->ground, "ground", h + shaders::kGroundVs, h + shaders::kSunVisibility + shaders::kGroundFs, false},
      {&impl->depth, "depth", h + shaders::kDepthVs, h + shaders::kDepthFs, false},
      {&impl->feedback, "feedback", h + shaders::kObjectVs, h + shaders::kFeedbackFs, true},
  };
  for (const auto& s : specs) {
    auto p = detail::buildProgram(s.name, s.vs, s.fs, s.feedback ? varyings : nullptr, s.feedback ? 1 : 0);
    if (!p) return makeError("renderer: " + p.error().message);
    *s.out = std::move(p.value());
  }
  if (o.samples < 1 || o.samples > 64)
    return makeError("renderer: samples " + std::to_string(o.samples) + " outside 1..64");
  if (o.samples > 1) {
    GLint maxSamples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &maxSamples);
    impl->samples = std::max(1, std::min(o.samples, static_cast<int>(maxSamples)));
  }
  impl->emptyVao = detail::makeVertexArray();
  impl->bgTex0 = detail::makeTexture();
  impl->bgTex1 = detail::makeTexture();
  // Shadow map: 24-bit depth with hardware comparison (sampler2DShadow), linear filter = 2×2 PCF per tap.
  impl->shadowMap = detail::makeTexture();
  glBindTexture(GL_TEXTURE_2D, impl->shadowMap.get());
  glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, o.shadowMapSize, o.shadowMapSize, 0, GL_DEPTH_COMPONENT,
               GL_UNSIGNED_INT, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
  GLint previousFbo = 0;
  glGetIntegerv(GL_FRAMEBUFFER_BINDING, &previousFbo);
  impl->shadowFbo = detail::makeFramebuffer();
  glBindFramebuffer(GL_FRAMEBUFFER, impl->shadowFbo.get());
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, impl->shadowMap.get(), 0);
  const GLenum none = GL_NONE;
  glDrawBuffers(1, &none);
  glReadBuffer(GL_NONE);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    return makeError("renderer: the shadow-map framebuffer is incomplete");
  glBindFramebuffer(GL_FRAMEBUFFER, static_cast<GLuint>(previousFbo));
  // Shadow-catcher quad on z = 0 (two triangles).
  const float e = static_cast<float>(o.groundExtent_m);
  const float quad[] = {-e, -e, 0, e, -e, 0, e, e, 0, -e, -e, 0, e, e, 0, -e, e, 0};
  impl->groundVao = detail::makeVertexArray();
  impl->groundVbo = detail::makeBuffer();
  glBindVertexArray(impl->groundVao.get());
  glBindBuffer(GL_ARRAY_BUFFER, impl->groundVbo.get());
  glBufferData(GL_ARRAY_BUFFER, sizeof quad, quad, GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 12, nullptr);
  glBindVertexArray(0);
  if (Status s = detail::checkGl("renderer set-up"); !s) return makeError("renderer: " + s.error().message);
  return std::unique_ptr<Renderer>(new Renderer(std::move(impl)));
}

Status Renderer::setBackground(const ImageView& f) {
  if (Status s = f.validate(); !s) return makeError("renderer background: " + s.error().message);
  auto& I = *impl_;
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  // Upload one plane with an explicit stride: GL_UNPACK_ROW_LENGTH when the stride is a whole number of texels,
  // else row by row.
  auto upload = [](GLuint tex, GLenum internal, GLenum format, int w, int h, int bytesPerTexel, const std::uint8_t* p,
                   std::size_t stride) {
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    if (stride % static_cast<std::size_t>(bytesPerTexel) == 0) {
      glPixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(stride / static_cast<std::size_t>(bytesPerTexel)));
      glTexImage2D(GL_TEXTURE_2D, 0, static_cast<GLint>(internal), w, h, 0, format, GL_UNSIGNED_BYTE, p);
    } else {
      glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
      glTexImage2D(GL_TEXTURE_2D, 0, static_cast<GLint>(internal), w, h, 0, format, GL_UNSIGNED_BYTE, nullptr);
      for (int y = 0; y < h; ++y)
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, y, w, 1, format, GL_UNSIGNED_BYTE,
                        p + static_cast<std::size_t>(y) * stride);
    }
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  };
  switch (f.format) {
    case PixelFormat::Rgb8:
    case PixelFormat::Bgr8:
      upload(I.bgTex0.get(), GL_RGB8, GL_RGB, f.width, f.height, 3, f.data, f.stride);
      I.bgFormat = f.format == PixelFormat::Rgb8 ? 1 : 2;
      break;
    case PixelFormat::Gray8:
      upload(I.bgTex0.get(), GL_R8, GL_RED, f.width, f.height, 1, f.data, f.stride);
      I.bgFormat = 3;
      break;
    case PixelFormat::Yuyv:
      upload(I.bgTex0.get(), GL_RGBA8, GL_RGBA, f.width / 2, f.height, 4, f.data, f.stride);
      I.bgFormat = 4;
      break;
    case PixelFormat::Nv12:
      upload(I.bgTex0.get(), GL_R8, GL_RED, f.width, f.height, 1, f.data, f.stride);
      upload(I.bgTex1.get(), GL_RG8, GL_RG, f.width / 2, f.height / 2, 2,
             f.data + f.stride * static_cast<std::size_t>(f.height), f.stride);
      I.bgFormat = 5;
      break;
  }
  I.bgSize = {f.width, f.height};
  I.dirty = true;  // a new camera frame is always a change
  return detail::checkGl("background upload");
}

void Renderer::setBackgroundColour(const Vec3& srgb) {
  if (impl_->bgFormat != 0 || impl_->bgColour != srgb) impl_->dirty = true;
  impl_->bgFormat = 0;
  impl_->bgColour = srgb;
}

Result<ObjectId> Renderer::addObject(const prt::PrtAsset& a) {
  const auto& m = a.mesh;
  const auto& t = a.transfer;
  if (Status s = mesh::validate(m); !s) return makeError("renderer: " + s.error().message);
  if (t.maxBand > kMaxRenderBand)
    return makeError("renderer: transfer band " + std::to_string(t.maxBand) + " above the renderer's maximum " +
                     std::to_string(kMaxRenderBand));
  if (t.vertexCount != m.vertexCount() ||
      t.coeffs.size() != t.vertexCount * static_cast<std::size_t>(t.channels * t.coeffCount()))
    return makeError("renderer: the transfer does not match the mesh '" + m.name + "'");
  GpuObject o;
  o.vertexCount = m.vertexCount();
  o.maxBand = t.maxBand;
  o.channels = t.channels;
  o.texelsPerChannel = (t.coeffCount() + 3) / 4;
  o.albedo = m.albedo;
  o.bounds = mesh::bounds(m);
  o.asset = a;
  o.surfaceAlbedo = usesSurfaceAlbedo(a);
  const bool textured = !a.texture.empty() && !m.uvs.empty();
  o.albedoSource = textured ? 2 : !m.colours.empty() ? 1 : 0;
  o.skyTimesAlbedo = t.channels == 1 || !t.receiverAlbedoIncluded;
  if (textured) {
    if (Status s = mesh::validate(a.texture); !s) return makeError("renderer: '" + m.name + "': " + s.error().message);
    GLint maxTex = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxTex);
    if (a.texture.levels[0].width > maxTex || a.texture.levels[0].height > maxTex)
      return makeError("renderer: '" + m.name + "': its " + std::to_string(a.texture.levels[0].width) + "x" +
                       std::to_string(a.texture.levels[0].height) + " texture is above the GPU's " +
                       std::to_string(maxTex));
  }
  // Vertex layout: position, normal (the procedural models', 24 bytes, as always); with a surface albedo also
  // uv and colour (44 bytes; zeros where the asset has none).
  const int floatsPerVertex = o.surfaceAlbedo ? 11 : 6;
  std::vector<float> interleaved;
  interleaved.reserve(static_cast<std::size_t>(floatsPerVertex) * m.vertexCount());
  for (std::size_t i = 0; i < m.vertexCount(); ++i) {
    for (int k = 0; k < 3; ++k) interleaved.push_back(m.positions[i][k]);
    for (int k = 0; k < 3; ++k) interleaved.push_back(m.normals[i][k]);
    if (o.surfaceAlbedo) {
      for (int k = 0; k < 2; ++k) interleaved.push_back(m.uvs.empty() ? 0.0f : m.uvs[i][k]);
      for (int k = 0; k < 3; ++k) interleaved.push_back(m.colours.empty() ? 0.0f : m.colours[i][k]);
    }
  }
  const GLsizei stride = floatsPerVertex * 4;
  o.vao = detail::makeVertexArray();
  o.vbo = detail::makeBuffer();
  o.ibo = detail::makeBuffer();
  glBindVertexArray(o.vao.get());
  glBindBuffer(GL_ARRAY_BUFFER, o.vbo.get());
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(interleaved.size() * 4), interleaved.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(12));
  if (o.surfaceAlbedo) {
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(24));
    glEnableVertexAttribArray(3);
    glVertexAttribPointer(3, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(32));
  }
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, o.ibo.get());
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(m.indices.size() * 4), m.indices.data(),
               GL_STATIC_DRAW);
  glBindVertexArray(0);
  o.indexCount = static_cast<GLsizei>(m.indices.size());
  // Transfer texture: texel index (v·channels + c)·texelsPerChannel + k, zero-padded to whole texels.
  const std::size_t texels = m.vertexCount() * static_cast<std::size_t>(o.channels * o.texelsPerChannel);
  const std::size_t rows = (texels + kTransferTexWidth - 1) / kTransferTexWidth;
  std::vector<float> tex(rows * kTransferTexWidth * 4, 0.0f);
  const auto nc = static_cast<std::size_t>(t.coeffCount());
  for (std::size_t v = 0; v < m.vertexCount(); ++v) {
    for (int c = 0; c < o.channels; ++c) {
      const auto src = t.at(v, c);
      const std::size_t base = (v * static_cast<std::size_t>(o.channels) + static_cast<std::size_t>(c)) *
                               static_cast<std::size_t>(o.texelsPerChannel) * 4;
      std::copy(src.begin(), src.begin() + static_cast<std::ptrdiff_t>(nc),
                tex.begin() + static_cast<std::ptrdiff_t>(base));
    }
  }
  GLint maxTex = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxTex);
  if (rows > static_cast<std::size_t>(maxTex))
    return makeError("renderer: '" + m.name + "' needs a " + std::to_string(rows) +
                     "-row transfer texture, the GPU allows " + std::to_string(maxTex));
  o.transfer = detail::makeTexture();
  glBindTexture(GL_TEXTURE_2D, o.transfer.get());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, kTransferTexWidth, static_cast<GLsizei>(rows), 0, GL_RGBA, GL_FLOAT,
               tex.data());
  if (textured) {
    // The albedo texture: 8-bit sRGB as GL_SRGB8 (sampling decodes to linear light before filtering), its whole
    // mip chain as the asset carries it (built in linear light by facelight-bake), trilinear.
    o.albedoTex = detail::makeTexture();
    glBindTexture(GL_TEXTURE_2D, o.albedoTex.get());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    const auto& levels = a.texture.levels;
    for (std::size_t l = 0; l < levels.size(); ++l)
      glTexImage2D(GL_TEXTURE_2D, static_cast<GLint>(l), GL_SRGB8, levels[l].width, levels[l].height, 0, GL_RGB,
                   GL_UNSIGNED_BYTE, levels[l].rgb.data());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_BASE_LEVEL, 0);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, static_cast<GLint>(levels.size()) - 1);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    const GLint wrap = a.texture.repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap);
  }
  if (Status s = detail::checkGl("object upload"); !s) return makeError("renderer: " + s.error().message);
  impl_->objects.push_back(std::move(o));
  impl_->dirty = true;
  return impl_->objects.size() - 1;
}

void Renderer::setObjectPose(ObjectId id, const Iso3& T) {
  auto& o = impl_->objects.at(id);
  if (!o.T_world_object.isApprox(T, 0.0)) impl_->dirty = true;
  o.T_world_object = T;
}

void Renderer::setObjectVisible(ObjectId id, bool visible) {
  auto& o = impl_->objects.at(id);
  if (o.visible != visible) impl_->dirty = true;
  o.visible = visible;
}

void Renderer::setCamera(const Camera& c) {
  auto& cur = impl_->camera;
  if (cur.fx != c.fx || cur.fy != c.fy || cur.cx != c.cx || cur.cy != c.cy || cur.width != c.width ||
      cur.height != c.height || cur.near_m != c.near_m || cur.far_m != c.far_m ||
      !cur.T_camera_world.isApprox(c.T_camera_world, 0.0))
    impl_->dirty = true;
  cur = c;
}

Status Renderer::setLight(const SceneLight& l) {
  if (!l.sunDirection.allFinite() || l.sunDirection.norm() < 1e-12)
    return makeError("renderer light: the sun direction must be finite and non-zero");
  if (!l.sunIrradiance.allFinite() || l.sunIrradiance.minCoeff() < 0)
    return makeError("renderer light: the sun irradiance must be finite and >= 0");
  const bool empty = l.sky.channel[0].empty() && l.sky.channel[1].empty() && l.sky.channel[2].empty();
  if (!empty && l.sky.band() < 0)
    return makeError("renderer light: sky channels must have the same square number of coefficients");
  for (const auto& ch : l.sky.channel)
    for (double c : ch)
      if (!std::isfinite(c)) return makeError("renderer light: non-finite sky coefficient");
  if (l == impl_->light) return {};
  if (l.sky.channel != impl_->light.sky.channel) ++impl_->lightGeneration;
  impl_->light = l;
  impl_->dirty = true;
  return {};
}

void Renderer::setToneMapping(const ToneMapping& t) {
  if (t == impl_->tone) return;
  impl_->tone = t;
  impl_->dirty = true;
}

void Renderer::setShadingModel(ShadingModel m) {
  if (m != impl_->options.shading) impl_->dirty = true;
  impl_->options.shading = m;
}

void Renderer::setReuseShadowMap(bool reuse) {
  impl_->options.reuseShadowMap = reuse;
  if (!reuse) impl_->shadowKey.reset();
}

void Renderer::setMaxBand(int band) {
  band = std::clamp(band, 0, kMaxRenderBand);
  if (band != impl_->options.maxBand) impl_->dirty = true;
  impl_->options.maxBand = band;
}

sh::CoeffsRgb lightingInObjectFrame(const sh::CoeffsRgb& worldSky, const Mat3& R_world_object, int maxBand) {
  const int skyBand = worldSky.band();
  if (skyBand < 0) return {};
  const int band = std::min(skyBand, maxBand);
  sh::CoeffsRgb out;
  for (int c = 0; c < 3; ++c) {
    const auto& src = worldSky.channel[static_cast<std::size_t>(c)];
    out.channel[static_cast<std::size_t>(c)].assign(src.begin(), src.begin() + shCount(band));
  }
  // L_object(s) = L_world(R s): the coefficients rotated by R⁻¹ = Rᵀ (sh::Rotation carries f to f(R⁻¹ s)).
  auto rot = sh::Rotation::fromMatrix(R_world_object.transpose(), band);
  if (rot) rot->apply(out);
  return out;
}

sh::CoeffsRgb Renderer::objectLighting(ObjectId id) {
  auto& I = *impl_;
  auto& o = I.objects.at(id);
  const Mat3 R = o.T_world_object.linear();
  const int band = std::min(I.options.maxBand, o.maxBand);
  if (o.cachedLightGeneration == I.lightGeneration && o.cachedBand == band && o.cachedRotation == R) {
    ++stats_.rotationsReused;
    return o.lighting;
  }
  o.lighting = lightingInObjectFrame(I.light.sky, R, band);
  o.cachedRotation = R;
  o.cachedLightGeneration = I.lightGeneration;
  o.cachedBand = band;
  ++stats_.rotationsComputed;
  return o.lighting;
}

namespace {

/// Sets the transfer-program uniforms of one object (shared by drawing and transform feedback).
void setTransferUniforms(const Program& p, const GpuObject& o, const sh::CoeffsRgb& lighting) {
  const int band = lighting.band();
  std::array<float, 3 * kTexelsPerChannelMax * 4> packed{};
  int used = 0;
  if (band >= 0) {
    const int n = shCount(band);
    used = (n + 3) / 4;
    for (int c = 0; c < 3; ++c)
      for (int i = 0; i < n; ++i)
        packed[static_cast<std::size_t>(c * kTexelsPerChannelMax * 4 + i)] =
            static_cast<float>(lighting.channel[static_cast<std::size_t>(c)][static_cast<std::size_t>(i)]);
  }
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_2D, o.transfer.get());
  glUniform1i(loc(p, "u_transfer"), 2);
  glUniform1i(loc(p, "u_texWidth"), kTransferTexWidth);
  glUniform1i(loc(p, "u_channels"), o.channels);
  glUniform1i(loc(p, "u_texelsPerChannel"), o.texelsPerChannel);
  glUniform1i(loc(p, "u_texelsUsed"), used);
  glUniform4fv(loc(p, "u_light"), 3 * kTexelsPerChannelMax, packed.data());
  glUniform3f(loc(p, "u_albedo"), o.albedo.x(), o.albedo.y(), o.albedo.z());
}

/// The surface-albedo uniforms of one object (its program is a SURFACE_ALBEDO one).
void setSurfaceAlbedoUniforms(const Program& p, const GpuObject& o, bool lambert) {
  glUniform1i(loc(p, "u_albedoSource"), o.albedoSource);
  glUniform1i(loc(p, "u_skyTimesAlbedo"), lambert || o.skyTimesAlbedo ? 1 : 0);
  glActiveTexture(GL_TEXTURE4);
  glBindTexture(GL_TEXTURE_2D, o.albedoTex.get());
  glUniform1i(loc(p, "u_albedoTex"), 4);
}

/// The colour format of `framebuffer`'s first colour buffer, for a multisampled twin a blit can resolve into (the
/// formats must match: OpenGL ES 3.0 §4.3.3).
GLenum colourFormatOf(GLuint framebuffer) {
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  const GLenum attachment = framebuffer == 0 ? GL_BACK : GL_COLOR_ATTACHMENT0;
  GLint red = 0, alpha = 0;
  glGetFramebufferAttachmentParameteriv(GL_FRAMEBUFFER, attachment, GL_FRAMEBUFFER_ATTACHMENT_RED_SIZE, &red);
  glGetFramebufferAttachmentParameteriv(GL_FRAMEBUFFER, attachment, GL_FRAMEBUFFER_ATTACHMENT_ALPHA_SIZE, &alpha);
  if (red == 5) return GL_RGB565;
  return alpha > 0 ? GL_RGBA8 : GL_RGB8;
}

}  // namespace

Status Renderer::render(unsigned framebuffer) {
  auto& I = *impl_;
  const SceneLight& L = I.light;
  const bool sunOn = L.sunEnabled && L.sunDirection.z() > -0.05 && luminance(L.sunIrradiance) > 0;
  const bool anyVisible = std::any_of(I.objects.begin(), I.objects.end(), [](const GpuObject& o) { return o.visible; });
  const bool shadows = sunOn && L.sunShadows && anyVisible;
  const Vec3 sunDir = L.sunDirection.normalized();
  // Shadow pass: only when the sun or a caster moved since the map was drawn (or reuse is off).
  Eigen::Matrix4d lightVP = Eigen::Matrix4d::Identity();
  Impl::ShadowKey key;
  if (shadows) {
    key.sunDirection = L.sunDirection;
    for (const auto& o : I.objects) key.casters.emplace_back(o.visible, o.T_world_object.matrix());
  }
  const bool reuseShadow = shadows && I.options.reuseShadowMap && I.shadowKey && *I.shadowKey == key;
  if (reuseShadow) {
    lightVP = I.shadowViewProj;
    ++stats_.shadowPassesReused;
  } else if (shadows) {
    Vec3 lo = Vec3::Constant(1e30), hi = Vec3::Constant(-1e30);
    for (const auto& o : I.objects) {
      if (!o.visible) continue;
      for (int k = 0; k < 8; ++k) {
        const Vec3 corner((k & 1) ? o.bounds.max.x() : o.bounds.min.x(), (k & 2) ? o.bounds.max.y() : o.bounds.min.y(),
                          (k & 4) ? o.bounds.max.z() : o.bounds.min.z());
        const Vec3 w = o.T_world_object * corner;
        lo = lo.cwiseMin(w);
        hi = hi.cwiseMax(w);
      }
    }
    const Vec3 centre = 0.5 * (lo + hi);
    const double radius = std::max(0.5 * (hi - lo).norm(), 1e-3);
    lightVP = sunViewProj(sunDir, centre, radius, 50.0);
    glBindFramebuffer(GL_FRAMEBUFFER, I.shadowFbo.get());
    glViewport(0, 0, I.options.shadowMapSize, I.options.shadowMapSize);
    glEnable(GL_DEPTH_TEST);
    glDepthMask(GL_TRUE);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.5f, 4.0f);
    glUseProgram(I.depth.get());
    for (const auto& o : I.objects) {
      if (!o.visible) continue;
      const Eigen::Matrix4f m = toF(lightVP * o.T_world_object.matrix());
      glUniformMatrix4fv(loc(I.depth, "u_lightViewProjModel"), 1, GL_FALSE, m.data());
      glBindVertexArray(o.vao.get());
      glDrawElements(GL_TRIANGLES, o.indexCount, GL_UNSIGNED_INT, nullptr);
    }
    glDisable(GL_POLYGON_OFFSET_FILL);
    ++stats_.shadowPasses;
    I.shadowViewProj = lightVP;
    if (I.options.reuseShadowMap) I.shadowKey = std::move(key);
  }
  // Main pass: into the target, or into the multisampled framebuffer resolved into it at the end.
  GLuint mainFbo = framebuffer;
  if (I.samples > 1) {
    const GLenum format = colourFormatOf(framebuffer);
    if (format != I.msaaFormat) {
      I.msaaFbo = detail::makeFramebuffer();
      I.msaaColour = detail::makeRenderbuffer();
      I.msaaDepth = detail::makeRenderbuffer();
      glBindRenderbuffer(GL_RENDERBUFFER, I.msaaColour.get());
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, I.samples, format, I.width, I.height);
      glBindRenderbuffer(GL_RENDERBUFFER, I.msaaDepth.get());
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, I.samples, GL_DEPTH24_STENCIL8, I.width, I.height);
      glBindRenderbuffer(GL_RENDERBUFFER, 0);
      glBindFramebuffer(GL_FRAMEBUFFER, I.msaaFbo.get());
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, I.msaaColour.get());
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, I.msaaDepth.get());
      if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        I.msaaFbo = {};
        I.msaaFormat = GL_NONE;
        glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
        return makeError("renderer: the " + std::to_string(I.samples) + "x multisampled framebuffer is incomplete");
      }
      I.msaaFormat = format;
      // What the implementation made (it may round the count up: llvmpipe draws 2 as 4).
      GLint made = 0;
      glBindRenderbuffer(GL_RENDERBUFFER, I.msaaColour.get());
      glGetRenderbufferParameteriv(GL_RENDERBUFFER, GL_RENDERBUFFER_SAMPLES, &made);
      glBindRenderbuffer(GL_RENDERBUFFER, 0);
      if (made > 1) I.samples = made;
    }
    mainFbo = I.msaaFbo.get();
  }
  glBindFramebuffer(GL_FRAMEBUFFER, mainFbo);
  glViewport(0, 0, I.width, I.height);
  glDepthMask(GL_TRUE);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  // 1. the camera picture
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glDepthMask(GL_FALSE);
  glUseProgram(I.background.get());
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, I.bgTex0.get());
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, I.bgTex1.get());
  glUniform1i(loc(I.background, "u_tex0"), 0);
  glUniform1i(loc(I.background, "u_tex1"), 1);
  glUniform1i(loc(I.background, "u_format"), I.bgFormat);
  glUniform3f(loc(I.background, "u_colour"), static_cast<float>(I.bgColour.x()), static_cast<float>(I.bgColour.y()),
              static_cast<float>(I.bgColour.z()));
  glUniform2i(loc(I.background, "u_size"), I.bgSize.x(), I.bgSize.y());
  glBindVertexArray(I.emptyVao.get());
  glDrawArrays(GL_TRIANGLES, 0, 3);

  const Eigen::Matrix4f viewProj = toF(glProjection(I.camera) * glView(I.camera));
  const Eigen::Matrix4f lightVPf = toF(lightVP);
  const float texel = 1.0f / static_cast<float>(I.options.shadowMapSize);
  auto setSunUniforms = [&](const Program& p, float normalOffset) {
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_2D, I.shadowMap.get());
    glUniform1i(loc(p, "u_shadowMap"), 3);
    glUniformMatrix4fv(loc(p, "u_lightViewProj"), 1, GL_FALSE, lightVPf.data());
    glUniform1i(loc(p, "u_shadowsOn"), shadows ? 1 : 0);
    glUniform1f(loc(p, "u_shadowTexel"), texel);
    glUniform1f(loc(p, "u_normalOffset"), normalOffset);
  };
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDepthMask(GL_TRUE);
  // 2. the shadow catcher on the real ground: multiplies the picture, writes depth (hides what is underground)
  if (I.options.shadowCatcher && anyVisible) {
    glUseProgram(I.ground.get());
    glUniformMatrix4fv(loc(I.ground, "u_viewProj"), 1, GL_FALSE, viewProj.data());
    setSunUniforms(I.ground, 0.0f);
    const double sunCos = sunOn ? luminance(L.sunIrradiance) * std::max(sunDir.z(), 0.0) : 0.0;
    double skyE = 0;
    if (L.sky.band() >= 0) {
      skyE = luminance(Vec3(sh::evalIrradiance(L.sky.channel[0], Vec3(0, 0, 1)),
                            sh::evalIrradiance(L.sky.channel[1], Vec3(0, 0, 1)),
                            sh::evalIrradiance(L.sky.channel[2], Vec3(0, 0, 1))));
    }
    glUniform1f(loc(I.ground, "u_sunCosE"), static_cast<float>(shadows ? sunCos : 0.0));
    glUniform1f(loc(I.ground, "u_skyE"), static_cast<float>(std::max(skyE, 0.0)));  // no shadows: ratio 1
    glUniform1f(loc(I.ground, "u_ratioExponent"), static_cast<float>(shadowRatioExponent(I.tone.camera)));
    glEnable(GL_BLEND);
    glBlendFunc(GL_DST_COLOR, GL_ZERO);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.0f, 1.0f);
    glBindVertexArray(I.groundVao.get());
    glDrawArrays(GL_TRIANGLES, 0, 6);
    glDisable(GL_POLYGON_OFFSET_FILL);
    glDisable(GL_BLEND);
  }
  // 3. the objects
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  const bool lambert = I.options.shading == ShadingModel::Lambert;
  // The frame's uniforms, set once per program used (a scan's surface albedo has its own).
  const Program* current = nullptr;
  for (std::size_t id = 0; id < I.objects.size(); ++id) {
    const auto& o = I.objects[id];
    if (!o.visible) continue;
    const Program& prog =
        o.surfaceAlbedo ? (lambert ? I.lambertAlbedo : I.objectAlbedo) : (lambert ? I.lambert : I.object);
    if (current != &prog) {
      current = &prog;
      glUseProgram(prog.get());
      glUniformMatrix4fv(loc(prog, "u_viewProj"), 1, GL_FALSE, viewProj.data());
      setSunUniforms(prog, 0.01f);
      glUniform1i(loc(prog, "u_sunOn"), sunOn ? 1 : 0);
      glUniform3f(loc(prog, "u_sunDir"), static_cast<float>(sunDir.x()), static_cast<float>(sunDir.y()),
                  static_cast<float>(sunDir.z()));
      glUniform3f(loc(prog, "u_sunE"), static_cast<float>(L.sunIrradiance.x()), static_cast<float>(L.sunIrradiance.y()),
                  static_cast<float>(L.sunIrradiance.z()));
      glUniform1f(loc(prog, "uTmScale"), static_cast<float>(I.tone.key / std::max(I.tone.logAverage, 1e-12)));
      glUniform1f(loc(prog, "uTmInvWhite2"), static_cast<float>(1.0 / (I.tone.white * I.tone.white)));
      glUniform1i(loc(prog, "uTmSrgb"), 1);
      const CameraMapping cam = I.tone.camera.value_or(CameraMapping{});
      glUniform1i(loc(prog, "u_camOn"), I.tone.camera ? 1 : 0);
      glUniform1f(loc(prog, "u_camScale"), static_cast<float>(cam.signalPerRadiance));
      glUniform3f(loc(prog, "u_camWb"), static_cast<float>(cam.whiteBalance.x()),
                  static_cast<float>(cam.whiteBalance.y()), static_cast<float>(cam.whiteBalance.z()));
      glUniform1i(loc(prog, "u_camSrgb"), cam.srgb ? 1 : 0);
      glUniform1f(loc(prog, "u_camInvGamma"), static_cast<float>(1.0 / std::max(cam.gamma, 0.1)));
    }
    if (o.surfaceAlbedo) setSurfaceAlbedoUniforms(prog, o, lambert);
    const Eigen::Matrix4f model = o.T_world_object.matrix().cast<float>();
    glUniformMatrix4fv(loc(prog, "u_model"), 1, GL_FALSE, model.data());
    if (lambert) {
      glUniform3f(loc(prog, "u_albedo"), o.albedo.x(), o.albedo.y(), o.albedo.z());
      // Radiance of a white surface under the sky's DC term: (1/π)·Â_0·L_00·Y_00 = L_00 / (2√π).
      const auto& sky = L.sky;
      const double k = 1.0 / (2.0 * std::sqrt(kPi));
      const bool has = sky.band() >= 0;
      glUniform3f(loc(prog, "u_ambient"), has ? static_cast<float>(sky.channel[0][0] * k) : 0.0f,
                  has ? static_cast<float>(sky.channel[1][0] * k) : 0.0f,
                  has ? static_cast<float>(sky.channel[2][0] * k) : 0.0f);
    } else {
      setTransferUniforms(prog, o, objectLighting(id));
    }
    glBindVertexArray(o.vao.get());
    glDrawElements(GL_TRIANGLES, o.indexCount, GL_UNSIGNED_INT, nullptr);
  }
  glBindVertexArray(0);
  glDisable(GL_CULL_FACE);
  glDisable(GL_DEPTH_TEST);
  if (mainFbo != framebuffer) {
    // The resolve: every pixel's samples averaged into the target (a blit from a multisampled framebuffer).
    glBindFramebuffer(GL_READ_FRAMEBUFFER, mainFbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, framebuffer);
    glBlitFramebuffer(0, 0, I.width, I.height, 0, 0, I.width, I.height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    // The samples are not needed after it: a tiled GPU then need not write them back to memory.
    const GLenum attachments[] = {GL_COLOR_ATTACHMENT0, GL_DEPTH_STENCIL_ATTACHMENT};
    glInvalidateFramebuffer(GL_READ_FRAMEBUFFER, 2, attachments);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  }
  ++stats_.framesRendered;
  I.dirty = false;
  return detail::checkGl("render");
}

Result<bool> Renderer::renderIfChanged(unsigned framebuffer) {
  if (!impl_->dirty) {
    ++stats_.framesSkipped;
    return false;
  }
  if (Status s = render(framebuffer); !s) return s.error();
  return true;
}

Result<std::vector<Vec3f>> Renderer::vertexSkyRadiance(ObjectId id) {
  auto& I = *impl_;
  if (id >= I.objects.size()) return makeError("renderer: no object " + std::to_string(id));
  const auto& o = I.objects[id];
  glUseProgram(I.feedback.get());
  const Eigen::Matrix4f identity = Eigen::Matrix4f::Identity();
  glUniformMatrix4fv(loc(I.feedback, "u_model"), 1, GL_FALSE, identity.data());
  glUniformMatrix4fv(loc(I.feedback, "u_viewProj"), 1, GL_FALSE, identity.data());
  setTransferUniforms(I.feedback, o, objectLighting(id));
  Buffer out = detail::makeBuffer();
  glBindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, out.get());
  glBufferData(GL_TRANSFORM_FEEDBACK_BUFFER, static_cast<GLsizeiptr>(o.vertexCount * 12), nullptr, GL_STATIC_READ);
  auto tf = detail::makeTransformFeedback();
  glBindTransformFeedback(GL_TRANSFORM_FEEDBACK, tf.get());
  glBindBufferBase(GL_TRANSFORM_FEEDBACK_BUFFER, 0, out.get());
  // Nothing is rasterised, but a draw still needs a complete framebuffer: the shadow map's is always there.
  GLint previousFbo = 0;
  glGetIntegerv(GL_FRAMEBUFFER_BINDING, &previousFbo);
  glBindFramebuffer(GL_FRAMEBUFFER, I.shadowFbo.get());
  glEnable(GL_RASTERIZER_DISCARD);
  glBindVertexArray(o.vao.get());
  glBeginTransformFeedback(GL_POINTS);
  glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(o.vertexCount));
  glEndTransformFeedback();
  glDisable(GL_RASTERIZER_DISCARD);
  glBindFramebuffer(GL_FRAMEBUFFER, static_cast<GLuint>(previousFbo));
  glBindVertexArray(0);
  glBindTransformFeedback(GL_TRANSFORM_FEEDBACK, 0);
  std::vector<Vec3f> result(o.vertexCount);
  const void* p =
      glMapBufferRange(GL_TRANSFORM_FEEDBACK_BUFFER, 0, static_cast<GLsizeiptr>(o.vertexCount * 12), GL_MAP_READ_BIT);
  if (p == nullptr) return makeError("renderer: cannot map the transform-feedback buffer");
  const auto* f = static_cast<const float*>(p);
  for (std::size_t v = 0; v < o.vertexCount; ++v) result[v] = Vec3f(f[3 * v], f[3 * v + 1], f[3 * v + 2]);
  glUnmapBuffer(GL_TRANSFORM_FEEDBACK_BUFFER);
  glBindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, 0);
  if (Status s = detail::checkGl("transform feedback"); !s) return makeError("renderer: " + s.error().message);
  return result;
}

Vec3 cameraDisplay(const CameraMapping& m, const Vec3& radiance) {
  if (radiance.hasNaN()) return Vec3::Zero();
  Vec3 out;
  for (int c = 0; c < 3; ++c) {
    const double sig = std::clamp(m.signalPerRadiance * m.whiteBalance[c] * std::max(radiance[c], 0.0), 0.0, 1.0);
    out[c] = m.srgb ? (sig <= 0.0031308 ? 12.92 * sig : 1.055 * std::pow(sig, 1.0 / 2.4) - 0.055)
                    : std::pow(sig, 1.0 / std::max(m.gamma, 0.1));
  }
  return out;
}

double shadowRatioExponent(const std::optional<CameraMapping>& m) {
  if (!m || m->srgb) return 1.0 / 2.2;
  return 1.0 / std::max(m->gamma, 0.1);
}

ToneMapping estimateToneMapping(const prt::PrtAsset& a, const Iso3& T_world_object, const SceneLight& light, double key,
                                std::size_t maxVertices) {
  ToneMapping t;
  t.key = key;
  const std::size_t n = a.mesh.vertexCount();
  if (n == 0) return t;
  const sh::CoeffsRgb lighting =
      lightingInObjectFrame(light.sky, T_world_object.linear(), std::min(a.transfer.maxBand, kMaxRenderBand));
  std::array<std::vector<double>, 3> ch = lighting.channel;
  const Vec3 sunObj = T_world_object.linear().transpose() * light.sunDirection.normalized();
  const std::size_t step = std::max<std::size_t>(1, n / std::max<std::size_t>(maxVertices, 1));
  const double delta = 1e-4;
  double sumLog = 0;
  std::size_t count = 0;
  // A scan's albedo at a vertex: its colour, or its texture at a level whose texel is about a triangle's size.
  const bool surface = usesSurfaceAlbedo(a);
  const bool textured = !a.texture.empty() && !a.mesh.uvs.empty();
  const std::size_t level = textured ? std::min<std::size_t>(a.texture.levels.size() - 1, 3) : 0;
  auto albedoAt = [&](std::size_t v) -> Vec3f {
    if (!surface) return a.mesh.albedo;
    if (textured) return mesh::sampleLinear(a.texture.levels[level], a.mesh.uvs[v], a.texture.repeat);
    return a.mesh.colours.empty() ? a.mesh.albedo : a.mesh.colours[v];
  };
  for (std::size_t v = 0; v < n; v += step) {
    const Vec3f albedo = albedoAt(v);
    Vec3 L = lighting.band() >= 0 ? prt::shade(a.transfer, v, ch, albedo) : Vec3::Zero();
    L = L.cwiseMax(0.0);
    if (light.sunEnabled) {
      const double ndl = std::max(0.0, a.mesh.normals[v].cast<double>().dot(sunObj));
      L += (albedo.cast<double>().cwiseProduct(light.sunIrradiance)) * (ndl / kPi);
    }
    const double lw = luminance(L);
    sumLog += std::log(delta + (std::isfinite(lw) ? lw : 0.0));
    ++count;
  }
  t.logAverage = std::exp(sumLog / static_cast<double>(count));  // exp(mean log): numerics.md §4 (paper's typo)
  return t;
}

}  // namespace facelight::gl
