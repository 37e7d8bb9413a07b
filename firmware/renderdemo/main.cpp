// facelight-renderdemo: one frame of a site model on the marker, lit by the sky, over a background, to PNG.
//   facelight-renderdemo --model arch --sun-azimuth 135 --sun-elevation 40 -o arch.png
//   facelight-renderdemo --model assets/models/arch.flprt --background site.jpg -o out.png
//   facelight-renderdemo --model find.toml --samples 4 --background site.jpg -o find.png   (a scan at its placement,
//                                                                       framed: camera from the find's bounds)
//   facelight-renderdemo --sweep OUT_DIR [--sweep-size smoke|report]   (sweep.cpp: back_render.csv, .md)
//   facelight-renderdemo --scan-sweep OUT_DIR [--scan-sweep-size smoke|report]  (scan_sweep.cpp: scan_budget.csv)
#include <CLI/CLI.hpp>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>

#include "facelight/render/scene_presets.hpp"
#include "scan_sweep.hpp"
#include "sweep.hpp"

int main(int argc, char** argv) {
  using namespace facelight;
  gl::DemoScene s;
  std::string out = "renderdemo.png", background, kind = "shadowed";
  std::vector<double> colour;
  bool lambert = false;
  CLI::App app{"Render a site model over a background under a given sun to PNG (EGL surfaceless)"};
  app.add_option("--model", s.model,
                 "column_drum | arch | wall_stretch | PATH.flprt (version 1 or 2) | find.toml (the asset at its "
                 "placement)")
      ->capture_default_str();
  app.add_option("--sun-azimuth", s.sunAzimuth_deg, "degrees clockwise from north")->capture_default_str();
  app.add_option("--sun-elevation", s.sunElevation_deg, "degrees above the horizon")->capture_default_str();
  app.add_flag("--overcast", s.overcast, "CIE overcast sky, no sun");
  app.add_option("--turbidity", s.turbidity, "Preetham turbidity")->capture_default_str();
  app.add_option("--bands", s.renderBand, "sky SH bands used by the renderer (-1: the scene's plan)")
      ->capture_default_str();
  app.add_option("--bake-bands", s.bakeBand, "transfer band when baking a procedural model")->capture_default_str();
  app.add_option("--bake-samples", s.bakeSamples, "directions per vertex when baking")->capture_default_str();
  app.add_option("--kind", kind, "unshadowed | shadowed | interreflected (procedural models)")->capture_default_str();
  app.add_option("--background", background, "background picture (any format OpenCV reads)");
  app.add_option("--background-colour", colour, "background sRGB colour r,g,b in [0,1]")->delimiter(',')->expected(3);
  app.add_option("--width", s.width)->capture_default_str();
  app.add_option("--height", s.height)->capture_default_str();
  app.add_option("--camera-distance", s.cameraDistance_m, "metres")->capture_default_str();
  app.add_option("--camera-height", s.cameraHeight_m, "metres")->capture_default_str();
  app.add_option("--camera-target", s.cameraTargetHeight_m, "metres: the camera looks at (0, 0, this)")
      ->capture_default_str();
  app.add_option("--camera-azimuth", s.cameraAzimuth_deg, "degrees clockwise from north")->capture_default_str();
  app.add_flag("--lambert", lambert, "plain Lambert shading instead of transfer (comparison)");
  app.add_option("--samples", s.samples, "samples per pixel (4: 4x MSAA, clamped to the context's GL_MAX_SAMPLES)")
      ->capture_default_str();
  std::string frame = "auto";
  app.add_option("--frame", frame,
                 "auto | on | off: point the camera at the find's placed bounds (auto: for a .flprt or find.toml "
                 "when no --camera-distance, --camera-height or --camera-target is given)")
      ->capture_default_str();
  app.add_option("-o,--output", out, "PNG to write")->capture_default_str();
  renderdemo::SweepOptions sweep;
  app.add_option("--sweep", sweep.outDir,
                 "instead of one picture: the back path's render at each renderer setting against the best, error and "
                 "CPU per frame, in DIR/back_render.{csv,md} (a fixed scene; the options above are not used)");
  app.add_option("--sweep-size", sweep.size, "smoke (tiny pictures, 2 frames) | report (the daemon's sizes)")
      ->capture_default_str();
  app.add_option("--sweep-frames", sweep.frames,
                 "timed frames per setting and pass (0: the size's, smoke 2 x 1 pass, report 10 x 2)")
      ->capture_default_str();
  app.add_flag("--sweep-pictures", sweep.writePictures, "also write each setting's picture (back_render_NN.png)");
  renderdemo::ScanSweepOptions scanSweep;
  app.add_option("--scan-sweep", scanSweep.outDir,
                 "instead of one picture: the test scan at each budget (triangles x bands x texture) against its "
                 "source path-traced on the CPU (path_reference.hpp), error and CPU per frame, in DIR/scan_budget.{csv,md}");
  app.add_option("--scan-sweep-size", scanSweep.size, "smoke (≲ 20 s) | report")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (!scanSweep.outDir.empty()) {
    for (int i = 0; i < argc; ++i)
      scanSweep.commandLine += (i ? " " : "") + std::string(i ? argv[i] : "facelight-renderdemo");
    return renderdemo::runScanSweep(scanSweep);
  }
  if (!sweep.outDir.empty()) {
    for (int i = 0; i < argc; ++i)
      sweep.commandLine += (i ? " " : "") + std::string(i ? argv[i] : "facelight-renderdemo");
    return renderdemo::runRenderSweep(sweep);
  }
  auto k = prt::transferKindFromString(kind);
  if (!k) {
    std::fprintf(stderr, "facelight-renderdemo: %s\n", k.error().message.c_str());
    return 2;
  }
  s.bakeKind = *k;
  if (colour.size() == 3) s.backgroundColour = Vec3(colour[0], colour[1], colour[2]);
  if (lambert) s.shading = gl::ShadingModel::Lambert;
  if (frame != "auto" && frame != "on" && frame != "off") {
    std::fprintf(stderr, "facelight-renderdemo: --frame '%s': auto, on or off\n", frame.c_str());
    return 2;
  }
  auto find = gl::demoFind(s);
  if (!find) {
    std::fprintf(stderr, "facelight-renderdemo: %s\n", find.error().message.c_str());
    return 1;
  }
  for (const auto& note : find->notes) std::fprintf(stderr, "facelight-renderdemo: placement: %s\n", note.c_str());
  const prt::PrtAsset* asset = &find->asset;
  s.pose = find->T_marker_object;
  const bool fromFile = s.model.ends_with(".flprt") || s.model.ends_with(".toml");
  const bool cameraGiven =
      app.count("--camera-distance") + app.count("--camera-height") + app.count("--camera-target") > 0;
  if (frame == "on" || (frame == "auto" && fromFile && !cameraGiven)) {
    gl::frameFind(s, mesh::bounds(asset->mesh), s.pose);
    std::fprintf(stderr,
                 "facelight-renderdemo: framed: the camera %.2f m out and %.2f m up, looking at (%.2f, %.2f, %.2f)\n",
                 s.cameraDistance_m, s.cameraHeight_m, s.cameraTargetX_m, s.cameraTargetY_m, s.cameraTargetHeight_m);
  }
  cv::Mat picture;
  ImageView view;
  if (!background.empty()) {
    picture = cv::imread(background, cv::IMREAD_COLOR);
    if (picture.empty()) {
      std::fprintf(stderr, "facelight-renderdemo: '%s': cannot read the background picture\n", background.c_str());
      return 1;
    }
    view = ImageView{picture.data, picture.cols, picture.rows, picture.step[0], PixelFormat::Bgr8};
  }
  auto drawn = gl::renderDemo(s, *asset, background.empty() ? nullptr : &view);
  if (!drawn) {
    std::fprintf(stderr, "facelight-renderdemo: %s\n", drawn.error().message.c_str());
    return 1;
  }
  if (Status st = output::writePng(*drawn, out); !st) {
    std::fprintf(stderr, "facelight-renderdemo: %s\n", st.error().message.c_str());
    return 1;
  }
  std::printf("wrote %s (%dx%d, model %s, %zu vertices%s, %s)\n", out.c_str(), drawn->width, drawn->height,
              s.model.c_str(), asset->mesh.vertexCount(),
              asset->texture.empty() ? ""
                                     : (", texture " + std::to_string(asset->texture.levels[0].width) + "x" +
                                        std::to_string(asset->texture.levels[0].height))
                                           .c_str(),
              s.samples > 1 ? (std::to_string(s.samples) + "x MSAA asked").c_str() : "no MSAA");
  return 0;
}
