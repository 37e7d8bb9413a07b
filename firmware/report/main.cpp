// facelight-report: the one report of the three things the unit's user asked for — error against run time for every
// stage, the stiff and extreme cases, what each scene leaves out (docs/report.md). Runs each part's tool at the
// report's size (parts.cpp), reads its CSV into the common shape (stage_table.hpp) and writes, into --out:
//   index.md              every stage's table, picture and command; the stability table; the scene policy's rows
//   <stage>.csv, .png     one stage: setting, default, on the Pareto front, error, CPU ms; error against time
//   summary.md            the short version with the commit and date (docs/report.md is a copy of it)
//   parts.csv             each part's wall time and outcome
//   <part>/               the tools' own outputs and log.txt
//
//   ./run report                      (= facelight-report --out build/report)
//   facelight-report --part sun --part tags --size smoke --out /tmp/r
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <set>

#include "parts.hpp"

namespace fs = std::filesystem;
using namespace facelight;
using namespace facelight::report;

namespace {

// Where each program lives in the build tree (its CMake target's folder).
fs::path programIn(const fs::path& build, const std::string& target) {
  static const std::map<std::string, std::string> folder = {{"facelight-faceeval", "firmware/faceeval"},
                                                            {"facelight-eval", "firmware/eval"},
                                                            {"facelight-imueval", "firmware/imueval"},
                                                            {"facelight-sun", "firmware/sun"},
                                                            {"facelight-tageval", "firmware/tageval"},
                                                            {"facelight-stageeval", "firmware/stageeval"},
                                                            {"facelight-shreport", "firmware/shreport"},
                                                            {"facelight-bake", "firmware/bake"},
                                                            {"facelight-renderdemo", "firmware/renderdemo"},
                                                            {"facelight-sim", "firmware/sim"},
                                                            {"facelightd", "firmware/daemon"},
                                                            {"stability_test", "tests/stability"}};
  const auto f = folder.find(target);
  return build / (f == folder.end() ? "firmware" : f->second) / target;
}

std::string shell(const std::string& cmd) {
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[256];
    while (std::fgets(buf, sizeof buf, p)) out += buf;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

bool writeFile(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
  return static_cast<bool>(f);
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, std::fabs(v) >= 100 ? "%.0f" : std::fabs(v) >= 1 ? "%.2f" : "%.3g", v);
  return b;
}

// The summary's line for one stage: the default and the front's ends; `link`: the title links to the stage's section
// (index.md has the sections, summary.md — docs/report.md — does not).
std::string summaryRow(const StageTable& t, bool link) {
  const auto front = paretoFront(t.points);
  const Point* d = nullptr;
  const Point* fastest = nullptr;
  const Point* best = nullptr;
  for (std::size_t i = 0; i < t.points.size(); ++i) {
    const Point& p = t.points[i];
    if (p.isDefault) d = &p;
    if (!front[i]) continue;
    if (!fastest || p.cpuMs < fastest->cpuMs) fastest = &p;
    if (!best || p.error < best->error) best = &p;
  }
  auto cell = [](const Point* p) { return p ? "`" + p->setting + "` " + num(p->error) + " @ " + num(p->cpuMs) : ""; };
  return "| " + (link ? "[" + t.title + "](#" + t.id + ")" : t.title) + " | " + t.errorLabel + " / " + t.timeLabel +
         " | " + cell(d) + " | " + cell(fastest) + " | " + cell(best) + " | " + std::to_string(t.points.size()) +
         " |\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"facelight-report: error against run time for every stage, the stiff cases, what scenes leave out"};
  std::string out = "build/report", build = "build", source = ".", shared = "../shared", size = "report";
  std::vector<std::string> only;
  bool list = false, keepGoing = false;
  app.add_option("--out", out, "folder for index.md, summary.md, the stages' CSV and PNG")->capture_default_str();
  app.add_option("--build", build, "the build tree the tools are taken from")->capture_default_str();
  app.add_option("--source", source, "the checkout (scripts, assets; the commit named)")->capture_default_str();
  app.add_option("--shared", shared, "../shared (the data)")->capture_default_str();
  app.add_option("--size", size, "report (the committed numbers) or smoke (seconds a part: does it run and parse)")
      ->check(CLI::IsMember({"report", "smoke"}))
      ->capture_default_str();
  app.add_option("--part", only, "run only these parts (repeatable; --list names them)");
  app.add_flag("--list", list, "list the parts and their sizes, and exit");
  app.add_flag("--keep-going", keepGoing, "a failing part is reported in index.md and the others still run");
  CLI11_PARSE(app, argc, argv);

  const auto& all = parts();
  if (list) {
    for (const auto& p : all) std::printf("%-14s %s — %s\n", p.id.c_str(), p.title.c_str(), p.size.c_str());
    return 0;
  }
  std::set<std::string> known;
  for (const auto& p : all) known.insert(p.id);
  for (const auto& o : only)
    if (known.count(o) == 0) {
      std::fprintf(stderr, "facelight-report: no part '%s' (--list names them)\n", o.c_str());
      return 2;
    }
  Context ctx;
  ctx.source = fs::absolute(source).lexically_normal();
  ctx.shared = fs::absolute(shared).lexically_normal();
  const fs::path buildDir = fs::absolute(build).lexically_normal();
  ctx.program = [buildDir](const std::string& t) { return programIn(buildDir, t); };
  ctx.size = size == "smoke" ? Size::Smoke : Size::Report;
  const fs::path outDir = fs::absolute(out).lexically_normal();
  std::error_code ec;
  fs::create_directories(outDir, ec);
  if (ec) {
    std::fprintf(stderr, "facelight-report: %s: %s\n", outDir.c_str(), ec.message().c_str());
    return 2;
  }

  std::string index, indexStages, summaryStages, summaryOther, partsCsv = "part,outcome,wall_s\n", failures;
  std::string partsMd = "| part | input and size | wall time |\n|---|---|---|\n";
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t k = 0, selected = 0;
  for (const auto& p : all) selected += only.empty() || std::count(only.begin(), only.end(), p.id) ? 1 : 0;
  for (const auto& p : all) {
    if (!only.empty() && std::count(only.begin(), only.end(), p.id) == 0) continue;
    ++k;
    const double since = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "facelight-report: [%zu/%zu] %s (%s) — %.0f s so far\n", k, selected, p.id.c_str(),
                 p.size.c_str(), since);
    auto run = runPart(p, ctx, outDir / p.id);
    if (!run) {
      std::fprintf(stderr, "facelight-report: %s FAILED: %s\n", p.id.c_str(), run.error().message.c_str());
      partsCsv += p.id + ",failed,\n";
      partsMd += "| " + p.id + " | FAILED | |\n";
      failures += "- **" + p.id + " failed**: " + run.error().message + "\n";
      if (!keepGoing) return 1;
      continue;
    }
    if (run->skipped) {
      std::fprintf(stderr, "facelight-report: %s skipped: %s\n", p.id.c_str(), run->skipReason.c_str());
      partsCsv += p.id + ",skipped,\n";
      partsMd += "| " + p.id + " | skipped: " + run->skipReason + " | |\n";
      index += "## " + p.title + "\n\nSkipped: " + run->skipReason + ".\n\n";
      continue;
    }
    std::fprintf(stderr, "facelight-report: %s done in %.0f s\n", p.id.c_str(), run->wallSeconds);
    char wall[32];
    std::snprintf(wall, sizeof wall, "%.1f", run->wallSeconds);
    partsCsv += p.id + ",ok," + wall + "\n";
    partsMd += "| " + p.id + " | " + p.size + " | " + wall + " s |\n";
    for (const auto& t : run->output.stages) {
      if (!writeFile(outDir / (t.id + ".csv"), toCsv(t)) || !writePlot(t, outDir / (t.id + ".png"))) {
        std::fprintf(stderr, "facelight-report: cannot write %s/%s.csv or .png\n", outDir.c_str(), t.id.c_str());
        return 1;
      }
      index += "<a id=\"" + t.id + "\"></a>\n\n" + toMarkdown(t, t.id + ".png");
      indexStages += summaryRow(t, true);
      summaryStages += summaryRow(t, false);
    }
    if (!run->output.markdown.empty()) index += "## " + p.title + "\n\n" + run->output.markdown + "\n";
    if (!run->output.summary.empty()) summaryOther += "- " + run->output.summary + "\n";
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const std::string commit = shell("git -C '" + ctx.source.string() + "' rev-parse --short=12 HEAD 2>/dev/null");
  const bool dirty =
      !shell("git -C '" + ctx.source.string() + "' status --porcelain --untracked-files=no 2>/dev/null").empty();
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  const std::string made =
      "Made from commit " + (commit.empty() ? std::string("(not a git checkout)") : commit) +
      (dirty ? " with uncommitted changes" : "") + " on " + date + " by `facelight-report --size " + size + "` in " +
      std::to_string(static_cast<int>(total / 60)) + " min " + std::to_string(static_cast<int>(total) % 60) + " s.";
  const std::string head =
      "| stage | error / time | shipped default | fastest on the front | most accurate on the front | settings |\n"
      "|---|---|---|---|---|---|\n";
  std::string indexMd = "# facelight: error against run time, stiff cases, what scenes leave out\n\n" + made +
                        " Every time is CPU time on one core unless its column says otherwise; each part's own "
                        "output and log are in its folder.\n\n";
  if (!failures.empty()) indexMd += "## Failed parts\n\n" + failures + "\n";
  indexMd +=
      "## Summary\n\n" + head + indexStages + "\n" + summaryOther + "\n" + index + "## The parts\n\n" + partsMd;
  std::string summaryMd =
      "# The report\n\nThe short version of `./run report` (facelight-report; the full report, with every stage's "
      "table, picture and command, is build/report/index.md). " +
      made +
      "\n\nEach stage: the shipped default, and the two ends of the Pareto front (error @ CPU ms per call on one "
      "core).\n\n" +
      head + summaryStages + "\n" + summaryOther +
      "\n## The parts, their inputs and sizes\n\nEach part is one of the project's tools at the size below "
      "(firmware/report/parts.cpp; `facelight-report --list`); tests/report runs every part at a smoke size and "
      "fails when a command or a column it reads has gone.\n\n" +
      partsMd;
  if (!writeFile(outDir / "index.md", indexMd) || !writeFile(outDir / "summary.md", summaryMd) ||
      !writeFile(outDir / "parts.csv", partsCsv)) {
    std::fprintf(stderr, "facelight-report: cannot write into %s\n", outDir.c_str());
    return 1;
  }
  std::fprintf(stderr, "facelight-report: %s/index.md (and summary.md, parts.csv) in %.0f s%s\n", outDir.c_str(), total,
               failures.empty() ? "" : "; some parts FAILED");
  return failures.empty() ? 0 : 1;
}
