#include "scan.hpp"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "bake_loop.hpp"
#include "facelight/render/find_placement.hpp"
#include "facelight/render/prt_asset.hpp"
#include "facelight/render/simplify.hpp"
#include "facelight/render/test_scan.hpp"
#include "facelight/render/texture.hpp"

namespace facelight::bake {
namespace {

double peakRssMiB() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // ru_maxrss is KiB on Linux
}

class Clock {
 public:
  double lap() {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    return s;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

void say(const std::string& s) { std::fprintf(stderr, "facelight-bake: %s\n", s.c_str()); }

}  // namespace

int runScanBake(const ScanOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  Clock clock;
  nlohmann::json rep;
  rep["command"] = o.commandLine;
  rep["input"] = o.input.string();
  rep["output"] = o.output.string();

  // ---- import ---------------------------------------------------------------------------------------------------
  auto imp = mesh::importScan(o.input, o.import);
  if (!imp) {
    say(imp.error().message);
    return 1;
  }
  mesh::ScanImport& scan = imp.value();
  const double importS = clock.lap();
  for (const auto& n : scan.notes) say("note: " + n);
  mesh::Mesh& src = scan.mesh;
  std::fprintf(stderr,
               "facelight-bake: '%s': %.1f MiB, %zu mesh(es), %zu vertices, %zu triangles, colour: %s%s, up %c, "
               "unit %s (%.2f s)\n",
               o.input.string().c_str(), static_cast<double>(scan.fileBytes) / 1048576.0, scan.meshesInFile,
               src.vertexCount(), src.triangleCount(), std::string(mesh::toString(scan.colour)).c_str(),
               scan.colour == mesh::ColourSource::Texture
                   ? (" " + std::to_string(scan.texture.width) + "x" + std::to_string(scan.texture.height)).c_str()
                   : "",
               scan.upUsed, std::string(mesh::toString(o.import.unit)).c_str(), importS);
  rep["source"] = {{"file_bytes", scan.fileBytes},
                   {"meshes", scan.meshesInFile},
                   {"vertices", src.vertexCount()},
                   {"triangles", src.triangleCount()},
                   {"colour", std::string(mesh::toString(scan.colour))},
                   {"texture", scan.texture.empty() ? nlohmann::json(nullptr)
                                                    : nlohmann::json{{"width", scan.texture.width},
                                                                     {"height", scan.texture.height},
                                                                     {"reference", scan.textureName}}},
                   {"up", std::string(1, scan.upUsed)},
                   {"unit", std::string(mesh::toString(o.import.unit))},
                   {"degenerate_triangles_dropped", scan.degenerateDropped},
                   {"non_manifold_edges", scan.nonManifoldEdges},
                   {"border_edges", scan.borderEdges},
                   {"normals_computed", scan.normalsComputed},
                   {"notes", scan.notes}};

  // ---- into the model frame: x, y centred, base on z = 0 ---------------------------------------------------------
  Vec3f shift(0, 0, 0);
  if (o.recentre) {
    const mesh::Bounds b = mesh::bounds(src);
    shift = Vec3f(-b.centre().x(), -b.centre().y(), -b.min.z());
    for (auto& p : src.positions) p += shift;
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "moved by (%.4f, %.4f, %.4f) m into the model frame (x, y centred, base on z = 0; --keep-origin "
                  "leaves it)",
                  static_cast<double>(shift.x()), static_cast<double>(shift.y()), static_cast<double>(shift.z()));
    say(buf);
  }
  rep["model_frame_shift_m"] = {shift.x(), shift.y(), shift.z()};

  // ---- simplify -------------------------------------------------------------------------------------------------
  mesh::SimplifyOptions so;
  so.targetTriangles = o.triangles;
  so.lockBorder = o.lockBorder;
  auto simp = mesh::simplify(src, so);
  if (!simp) {
    say(simp.error().message);
    return 1;
  }
  mesh::Mesh& m = simp->mesh;
  const double simplifyS = clock.lap();
  if (!simp->reachedTarget)
    say("note: the simplifier stopped at " + std::to_string(m.triangleCount()) + " triangles, above the budget of " +
        std::to_string(o.triangles) +
        (o.lockBorder ? " (the locked border and the UV seams hold it; --no-lock-border "
                        "frees the border)"
                      : " (the UV seams hold it)"));
  const mesh::HausdorffEstimate hd = mesh::hausdorff(src, m, o.errorSamples, 1);
  const double errorS = clock.lap();
  std::fprintf(stderr,
               "facelight-bake: simplified %zu -> %zu triangles (budget %zu), %zu vertices (%.2f s); error against "
               "the source: meshoptimizer %.3g (relative) = %.3f mm, sampled distance (%zu points each way) "
               "source->result max %.3f mm mean %.4f mm, result->source max %.3f mm: Hausdorff ~ %.3f mm (%.2f s)\n",
               simp->sourceTriangles, m.triangleCount(), o.triangles, m.vertexCount(), simplifyS, simp->errorRelative,
               1000 * simp->errorMetres, o.errorSamples, 1000 * hd.sourceToResult.max, 1000 * hd.sourceToResult.mean,
               1000 * hd.resultToSource.max, 1000 * hd.hausdorff(), errorS);
  auto dist = [](const mesh::SurfaceDistance& d) {
    return nlohmann::json{
        {"max_m", d.max}, {"mean_m", d.mean}, {"rms_m", d.rms}, {"p99_m", d.p99}, {"samples", d.samples}};
  };
  rep["simplify"] = {{"budget_triangles", o.triangles},
                     {"triangles", m.triangleCount()},
                     {"vertices", m.vertexCount()},
                     {"reached_budget", simp->reachedTarget},
                     {"lock_border", o.lockBorder},
                     {"meshopt_error_relative", simp->errorRelative},
                     {"meshopt_error_m", simp->errorMetres},
                     {"source_to_result", dist(hd.sourceToResult)},
                     {"result_to_source", dist(hd.resultToSource)},
                     {"hausdorff_m", hd.hausdorff()},
                     {"meshoptimizer_version", mesh::meshoptimizerVersion()}};

  // ---- texture: downsized, mips ----------------------------------------------------------------------------------
  mesh::TextureMips tex;
  if (scan.colour == mesh::ColourSource::Texture) {
    tex = mesh::buildMips(mesh::downsize(scan.texture, o.texturePx), scan.textureRepeat);
    scan.texture = {};  // the full-size picture is no longer needed
  } else {
    m.uvs.clear();
  }
  if (scan.colour != mesh::ColourSource::VertexColours) m.colours.clear();
  const double textureS = clock.lap();
  if (!tex.empty())
    std::fprintf(stderr, "facelight-bake: texture %dx%d, %zu mip levels, sRGB 8-bit (%.2f s)\n", tex.levels[0].width,
                 tex.levels[0].height, tex.levels.size(), textureS);
  rep["texture"] = tex.empty() ? nlohmann::json(nullptr)
                               : nlohmann::json{{"width", tex.levels[0].width},
                                                {"height", tex.levels[0].height},
                                                {"levels", tex.levels.size()},
                                                {"format", "RGB8 sRGB"}};

  // ---- bake -------------------------------------------------------------------------------------------------------
  prt::BakeSettings s = o.bake;
  if (s.kind == prt::TransferKind::Interreflected) {
    s.excludeReceiverAlbedo = true;  // the renderer multiplies the albedo it samples
    if (!tex.empty()) {
      // The bounces' albedo: the texture around each vertex (a level whose texel is about a triangle's size).
      const std::size_t level = std::min<std::size_t>(tex.levels.size() - 1, 3);
      s.vertexAlbedo.resize(m.vertexCount());
      for (std::size_t i = 0; i < m.vertexCount(); ++i)
        s.vertexAlbedo[i] = mesh::sampleLinear(tex.levels[level], m.uvs[i], tex.repeat).cwiseMin(1.0f).cwiseMax(0.0f);
    }
  }
  m.name = o.input.stem().string();
  auto baker = prt::TransferBaker::create(m, s, o.backend);
  if (!baker) {
    say(baker.error().message);
    return 1;
  }
  prt::TransferBaker& b = *baker.value();
  std::fprintf(stderr, "facelight-bake: baking %zu vertices, %s transfer, band %d, %zu samples, %s, %u threads\n",
               b.vertexCount(), std::string(prt::toString(s.kind)).c_str(), s.maxBand, b.samples().size(),
               s.kind == prt::TransferKind::Unshadowed ? "no rays" : std::string(b.backend()).c_str(), o.threads);
  const BakeRun run = runBake(b, o.threads);
  clock.lap();
  rep["bake"] = {{"kind", std::string(prt::toString(s.kind))},
                 {"band", s.maxBand},
                 {"samples", b.samples().size()},
                 {"bounces", s.kind == prt::TransferKind::Interreflected ? s.bounces : 0},
                 {"threads", o.threads},
                 {"backend", std::string(b.backend())},
                 {"rays", run.rays},
                 {"seconds", run.seconds}};

  prt::PrtAsset asset{std::move(m), b.result(), std::move(tex)};
  asset.transfer.receiverAlbedoIncluded = asset.transfer.channels != 3 || !s.excludeReceiverAlbedo;

  // ---- the checks of the placement ----------------------------------------------------------------------------------
  prt::FindPlacement place;
  place.name = asset.mesh.name;
  bool writePlace = false;
  if (!o.place.empty()) {
    std::error_code ec;
    if (std::filesystem::exists(o.place, ec)) {
      auto p = prt::readPlacement(o.place);
      if (!p) {
        say(p.error().message);
        return 1;
      }
      place = *p;
      std::error_code ec2;
      if (std::filesystem::weakly_canonical(place.asset, ec) != std::filesystem::weakly_canonical(o.output, ec2))
        say("note: '" + o.place.string() + "' places '" + place.asset.string() + "', not '" + o.output.string() + "'");
    } else {
      writePlace = true;
      const auto rel = std::filesystem::relative(std::filesystem::absolute(o.output),
                                                 std::filesystem::absolute(o.place).parent_path(), ec);
      place.asset = ec || rel.empty() ? o.output : rel;
    }
  }
  const auto issues = prt::checkPlacement(place, asset.mesh);
  for (const auto& i : issues) say("check: " + i.message);
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& i : issues) checks.push_back(i.message);
  rep["checks"] = checks;

  // ---- write ------------------------------------------------------------------------------------------------------
  auto bytes = prt::encodeAsset(asset, 2);
  if (!bytes) {
    say(bytes.error().message);
    return 1;
  }
  if (Status st = prt::writeFileAtomically(o.output, *bytes); !st) {
    say(st.error().message);
    return 1;
  }
  if (writePlace) {
    const std::string toml = prt::placementToml(place);
    if (Status st = prt::writeFileAtomically(
            o.place, std::span(reinterpret_cast<const std::uint8_t*>(toml.data()), toml.size()));
        !st) {
      say(st.error().message);
      return 1;
    }
    say("wrote the placement template '" + o.place.string() +
        "' (identity pose: edit pose.translation_m and "
        "rotation_rpy_deg to where the find lay)");
  }
  const double writeS = clock.lap();
  const double totalS = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rss = peakRssMiB();
  rep["asset_bytes"] = bytes->size();
  rep["seconds"] = {{"import", importS},   {"simplify", simplifyS}, {"error", errorS}, {"texture", textureS},
                    {"bake", run.seconds}, {"write", writeS},       {"total", totalS}};
  rep["peak_rss_mib"] = rss;
  std::fprintf(stderr,
               "facelight-bake: wrote %s (version 2, %.1f MiB): %zu vertices, %zu triangles, band %d; times: import "
               "%.2f s, simplify %.2f s, error %.2f s, texture %.2f s, bake %.2f s, write %.2f s, total %.2f s; "
               "peak memory %.0f MiB (ru_maxrss)\n",
               o.output.string().c_str(), static_cast<double>(bytes->size()) / 1048576.0, asset.mesh.vertexCount(),
               asset.mesh.triangleCount(), s.maxBand, importS, simplifyS, errorS, textureS, run.seconds, writeS, totalS,
               rss);
  if (!o.report.empty()) {
    const std::string text = rep.dump(2) + "\n";
    if (Status st = prt::writeFileAtomically(
            o.report, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
        !st) {
      say(st.error().message);
      return 1;
    }
  }
  return 0;
}

int runMakeTestScan(const std::filesystem::path& dir, std::size_t triangles, int texturePx) {
  mesh::TestScanParams p = mesh::testScanParamsFor(triangles);
  p.texturePx = texturePx;
  const mesh::TestScan s = mesh::makeTestScan(p);
  if (Status st = mesh::exportTestScan(s, dir); !st) {
    say(st.error().message);
    return 1;
  }
  std::fprintf(stderr,
               "facelight-bake: wrote the test scan (a %.2f m vessel, %zu triangles, %zu vertices, texture %dx%d) to "
               "%s: vessel.glb (y up, texture embedded), vessel.obj + vessel.mtl + vessel.png (y up), vessel.ply "
               "(z up, vertex colours: bake it with --up z)\n",
               static_cast<double>(p.height), s.mesh.triangleCount(), s.mesh.vertexCount(), s.texture.width,
               s.texture.height, dir.string().c_str());
  return 0;
}

}  // namespace facelight::bake
