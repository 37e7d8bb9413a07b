// facelight-renderdemo: one frame of a site model on the marker, lit by the sky, over a background, to PNG.
//   facelight-renderdemo --model arch --sun-azimuth 135 --sun-elevation 40 -o arch.png
//   facelight-renderdemo --model assets/models/arch.flprt --background site.jpg -o out.png
//   facelight-renderdemo --sweep OUT_DIR [--sweep-size smoke|report]   (sweep.cpp: back_render.csv, .md)
#include <CLI/CLI.hpp>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>

#include "facelight/render/scene_presets.hpp"
#include "sweep.hpp"

int main(int argc, char** argv) {
  using namespace facelight;
  gl::DemoScene s;
  std::string out = "renderdemo.png", background, kind = "shadowed";
  std::vector<double> colour;
  bool lambert = false;
  CLI::App app{"Render a site model over a background under a given sun to PNG (EGL surfaceless)"};
  app.add_option("--model", s.model, "column_drum | arch | wall_stretch | PATH.flprt")->capture_default_str();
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
  CLI11_PARSE(app, argc, argv);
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
  auto asset = gl::demoAsset(s);
  if (!asset) {
    std::fprintf(stderr, "facelight-renderdemo: %s\n", asset.error().message.c_str());
    return 1;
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
  auto frame = gl::renderDemo(s, *asset, background.empty() ? nullptr : &view);
  if (!frame) {
    std::fprintf(stderr, "facelight-renderdemo: %s\n", frame.error().message.c_str());
    return 1;
  }
  if (Status st = output::writePng(*frame, out); !st) {
    std::fprintf(stderr, "facelight-renderdemo: %s\n", st.error().message.c_str());
    return 1;
  }
  std::printf("wrote %s (%dx%d, model %s, %zu vertices)\n", out.c_str(), frame->width, frame->height, s.model.c_str(),
              asset->mesh.vertexCount());
  return 0;
}
