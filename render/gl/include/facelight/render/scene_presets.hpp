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
  std::string model = "arch";   ///< a site model name, or a .flprt asset path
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
  ShadingModel shading = ShadingModel::Transfer;
};

/// The model's transfer asset: read from a .flprt path, or baked now for a procedural model.
[[nodiscard]] Result<prt::PrtAsset> demoAsset(const DemoScene& s);
/// Renders the scene once on an EGL surfaceless output and returns the frame (`background` may be null).
[[nodiscard]] Result<output::RgbaFrame> renderDemo(const DemoScene& s, const prt::PrtAsset& asset,
                                                   const ImageView* background = nullptr);
/// The demo camera of a scene.
[[nodiscard]] Camera demoCamera(const DemoScene& s);

}  // namespace facelight::gl
