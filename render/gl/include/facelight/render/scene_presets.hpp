#pragma once
// Ready-made pieces shared by the demo, the golden-image tests, the benchmarks and the report: the procedural site
// models by name and the sky (render/sky, Preetham / CIE overcast) as the renderer's SceneLight.
#include <string>
#include <string_view>
#include <vector>

#include "facelight/render/mesh.hpp"
#include "facelight/render/renderer.hpp"

namespace facelight::gl {

/// "column_drum", "arch", "wall_stretch".
[[nodiscard]] std::vector<std::string> siteModelNames();
[[nodiscard]] Result<mesh::Mesh> siteModel(std::string_view name);

struct SkyLightOptions {
  Vec3 sunDirection{0, 0, 1};  ///< ENU, towards the sun
  bool overcast = false;
  double turbidity = 3.0;
  int skyBand = -1;  ///< bands of sky SH; −1: what render/sky's per-scene plan says (sun: 2, overcast: 1)
};
/// The sky as a SceneLight (sky radiance SH kcd/m², sun irradiance klux), with the plan's reason in `reason`.
[[nodiscard]] Result<SceneLight> skyLight(const SkyLightOptions& o, std::string* reason = nullptr);

}  // namespace facelight::gl

#include "facelight/render/output.hpp"
#include "facelight/render/prt_asset.hpp"

namespace facelight::gl {

/// One complete demo scene: a site model on the marker at the origin, a camera looking at it, the sky.
struct DemoScene {
  std::string model = "arch";   ///< a site model name, a .flprt asset path, or a find.toml (its placement: `pose`)
  double sunAzimuth_deg = 135;  ///< clockwise from north
  double sunElevation_deg = 40;
  bool overcast = false;
  double turbidity = 3.0;
  int renderBand = -1;  ///< sky bands used by the renderer; −1: the lighting plan's choice
  int bakeBand = 3;     ///< transfer band of procedural models baked on the fly
  int bakeSamples = 1024;
  prt::TransferKind bakeKind = prt::TransferKind::Shadowed;
  int width = 1280, height = 720;
  Vec3 backgroundColour{0.55, 0.50, 0.42};  ///< sRGB, when no picture is given
  double cameraDistance_m = 6.0;
  double cameraHeight_m = 1.8;
  double cameraTargetHeight_m = 1.1;  ///< the camera looks at (0, 0, this)
  double cameraAzimuth_deg = 200;     ///< where the camera stands, clockwise from north
  double horizontalFov_deg = 60;
  double cameraTargetX_m = 0;  ///< the camera looks at (this, cameraTargetY_m, cameraTargetHeight_m)
  double cameraTargetY_m = 0;
  ShadingModel shading = ShadingModel::Transfer;
  int samples = 1;               ///< RendererOptions::samples (4: 4x MSAA)
  Iso3 pose = Iso3::Identity();  ///< the find's pose on the marker (a find.toml's placement: demoFind)
};

/// A find ready to draw: its asset and where it stands in the marker layout's frame.
struct DrawnFind {
  prt::PrtAsset asset;
  Iso3 T_marker_object = Iso3::Identity();
  std::vector<std::string> notes;  ///< what the placement checks said (a find.toml's), one line each
};
/// The scene's model as a find: a site model (baked now), a .flprt (at the identity pose), or a find.toml
/// (prt::loadFind: its asset at its placement; a scale other than 1 is applied to the mesh's positions, which leaves
/// shadowed and unshadowed transfer as they are).
[[nodiscard]] Result<DrawnFind> demoFind(const DemoScene& s);

/// Points the scene's camera at a find: at the centre of its placed bounds, from the scene's azimuth, 15° above it,
/// at the distance where its bounding sphere fills about 80 % of the narrower field of view.
void frameFind(DemoScene& s, const mesh::Bounds& objectBounds, const Iso3& T_marker_object);

/// The model's transfer asset: read from a .flprt path, or baked now for a procedural model.
[[nodiscard]] Result<prt::PrtAsset> demoAsset(const DemoScene& s);
/// Renders the scene once on an EGL surfaceless output and returns the frame (`background` may be null).
[[nodiscard]] Result<output::RgbaFrame> renderDemo(const DemoScene& s, const prt::PrtAsset& asset,
                                                   const ImageView* background = nullptr);
/// The demo camera of a scene.
[[nodiscard]] Camera demoCamera(const DemoScene& s);

}  // namespace facelight::gl
