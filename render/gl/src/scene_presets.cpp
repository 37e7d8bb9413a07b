#include "facelight/render/scene_presets.hpp"

#include <cmath>

#include "facelight/render/procedural.hpp"
#include "facelight/render/sky_lighting.hpp"

namespace facelight::gl {

std::vector<std::string> siteModelNames() { return {"column_drum", "arch", "wall_stretch"}; }

Result<mesh::Mesh> siteModel(std::string_view name) {
  if (name == "column_drum") return mesh::columnDrum();
  if (name == "arch") return mesh::arch();
  if (name == "wall_stretch") return mesh::wallStretch();
  return makeError("site model '" + std::string(name) + "': expected column_drum, arch or wall_stretch");
}

Result<SceneLight> skyLight(const SkyLightOptions& o, std::string* reason) {
  sky::SkyParams p;
  p.sunDirection = o.sunDirection;
  p.turbidity = o.turbidity;
  p.condition = o.overcast ? sky::SkyCondition::Overcast : sky::SkyCondition::Clear;
  auto s = sky::Sky::create(p);
  if (!s) return s.error();
  sky::LightingPlan plan = o.skyBand >= 0 ? sky::fullPlan(*s, o.skyBand) : sky::planLighting(*s);
  const sky::SkyLighting l = sky::projectSky(*s, plan);
  if (reason != nullptr) *reason = plan.reason;
  SceneLight out;
  out.sky = l.skyRadiance;
  out.sunEnabled = l.hasSun && plan.sun;
  out.sunDirection = l.sunDirection;
  out.sunIrradiance = l.sunIlluminance;
  out.sunShadows = plan.sunShadow;
  return out;
}

}  // namespace facelight::gl

#include "facelight/render/find_placement.hpp"
#include "facelight/render/transfer.hpp"

namespace facelight::gl {

Result<DrawnFind> demoFind(const DemoScene& s) {
  if (!s.model.ends_with(".toml")) {
    auto a = demoAsset(s);
    if (!a) return a.error();
    return DrawnFind{std::move(*a), Iso3::Identity(), {}};
  }
  auto f = prt::loadFind(s.model);
  if (!f) return f.error();
  DrawnFind out;
  out.asset = std::move(f->asset);
  const auto& p = f->placement;
  if (p.scale != 1.0)
    for (auto& v : out.asset.mesh.positions) v *= static_cast<float>(p.scale);
  out.T_marker_object = Iso3::Identity();
  out.T_marker_object.linear() = p.rotation.normalized().toRotationMatrix();
  out.T_marker_object.translation() = p.translation_m;
  if (!p.name.empty()) out.asset.mesh.name = p.name;
  for (const auto& issue : f->issues) out.notes.push_back(issue.message);
  return out;
}

void frameFind(DemoScene& s, const mesh::Bounds& b, const Iso3& T) {
  Vec3 lo = Vec3::Constant(1e30), hi = Vec3::Constant(-1e30);
  for (int k = 0; k < 8; ++k) {
    const Vec3 corner((k & 1) ? b.max.x() : b.min.x(), (k & 2) ? b.max.y() : b.min.y(),
                      (k & 4) ? b.max.z() : b.min.z());
    const Vec3 w = T * corner;
    lo = lo.cwiseMin(w);
    hi = hi.cwiseMax(w);
  }
  const Vec3 c = 0.5 * (lo + hi);
  const double radius = std::max(0.5 * (hi - lo).norm(), 1e-3);
  const double halfH = degToRad(s.horizontalFov_deg) / 2;
  const double halfV = std::atan(std::tan(halfH) * s.height / std::max(s.width, 1));
  const double distance = radius / std::sin(std::min(halfH, halfV)) / 0.8;
  const double pitch = degToRad(15.0);
  s.cameraTargetX_m = c.x();
  s.cameraTargetY_m = c.y();
  s.cameraTargetHeight_m = c.z();
  s.cameraDistance_m = distance * std::cos(pitch);
  s.cameraHeight_m = c.z() + distance * std::sin(pitch);
}

Result<prt::PrtAsset> demoAsset(const DemoScene& s) {
  if (s.model.ends_with(".toml")) {
    auto f = demoFind(s);
    if (!f) return f.error();
    return std::move(f->asset);
  }
  if (s.model.ends_with(".flprt")) return prt::readAsset(s.model);
  auto m = siteModel(s.model);
  if (!m) return m.error();
  prt::BakeSettings b;
  b.kind = s.bakeKind;
  b.maxBand = s.bakeBand;
  b.samples = s.bakeSamples;
  auto t = prt::bakeTransfer(*m, b);
  if (!t) return t.error();
  return prt::PrtAsset{std::move(m.value()), std::move(t.value())};
}

Camera demoCamera(const DemoScene& s) {
  const double az = degToRad(s.cameraAzimuth_deg);
  const Vec3 eye(s.cameraTargetX_m + s.cameraDistance_m * std::sin(az),
                 s.cameraTargetY_m + s.cameraDistance_m * std::cos(az), s.cameraHeight_m);
  return lookAt(eye, Vec3(s.cameraTargetX_m, s.cameraTargetY_m, s.cameraTargetHeight_m), s.width, s.height,
                degToRad(s.horizontalFov_deg));
}

Result<output::RgbaFrame> renderDemo(const DemoScene& s, const prt::PrtAsset& asset, const ImageView* background) {
  output::SurfacelessOptions oo;
  oo.width = s.width;
  oo.height = s.height;
  auto out = output::SurfacelessOutput::create(oo);
  if (!out) return out.error();
  if (Status st = (*out)->beginFrame(); !st) return st.error();
  SkyLightOptions so;
  so.sunDirection = enuFromAzimuthZenith(degToRad(s.sunAzimuth_deg), degToRad(90.0 - s.sunElevation_deg));
  so.overcast = s.overcast;
  so.turbidity = s.turbidity;
  so.skyBand = s.renderBand;
  auto light = skyLight(so);
  if (!light) return light.error();
  RendererOptions ro;
  ro.shading = s.shading;
  ro.samples = s.samples;
  auto r = Renderer::create(s.width, s.height, ro);
  if (!r) return r.error();
  auto id = (*r)->addObject(asset);
  if (!id) return id.error();
  (*r)->setObjectPose(*id, s.pose);
  (*r)->setCamera(demoCamera(s));
  if (Status st = (*r)->setLight(*light); !st) return st.error();
  (*r)->setToneMapping(estimateToneMapping(asset, s.pose, *light));
  if (background != nullptr) {
    if (Status st = (*r)->setBackground(*background); !st) return st.error();
  } else {
    (*r)->setBackgroundColour(s.backgroundColour);
  }
  if (Status st = (*r)->render((*out)->drawFramebuffer()); !st) return st.error();
  if (Status st = (*out)->present(); !st) return st.error();
  return (*out)->lastFrame();
}

}  // namespace facelight::gl
