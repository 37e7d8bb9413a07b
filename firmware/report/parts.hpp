#pragma once
// The report's parts (facelight-report, docs/report.md): for each stage of the unit, the command that measures it
// (one of the project's own tools, at a size that fits the report's budget), and the reader that turns the tool's
// CSV into the report's common shape (stage_table.hpp). A part whose command has gone or whose output no longer has
// the columns its reader needs fails, with the reason (tests/report runs every part at its smoke size).
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "facelight/core/result.hpp"
#include "stage_table.hpp"

namespace facelight::report {

/// smoke: seconds per part, to prove the commands run and their outputs parse (tests/report); report: the sizes
/// the committed numbers come from (the whole report ≤ 20 minutes on the 2-core reference machine).
enum class Size { Smoke, Report };

struct Context {
  std::filesystem::path source;  ///< the checkout (scripts, assets)
  std::filesystem::path shared;  ///< ../shared (data)
  /// A program of the build by its CMake target name (facelight-sun, facelightd, stability_test, ...).
  std::function<std::filesystem::path(const std::string& target)> program;
  Size size = Size::Report;
};

struct Command {
  std::vector<std::string> argv;  ///< argv[0]: a program's file
  std::vector<std::string> env;   ///< extra KEY=VALUE
};

/// What a part adds to the report: stage tables (each with its CSV and picture) and Markdown sections of its own
/// (the stability table, the scene policy's rows).
struct PartOutput {
  std::vector<StageTable> stages;
  std::string markdown;
  std::string summary;  ///< one or two lines for docs/report.md (stage tables summarise themselves)
};

struct Part {
  std::string id;
  std::string title;
  std::string needs;  ///< a path under ../shared the part reads ("" none); absent: the part is skipped, visibly
  std::string size;   ///< the input and its size at Size::Report, in words
  std::function<std::vector<Command>(const Context&, const std::filesystem::path& dir)> commands;
  std::function<Result<PartOutput>(const Context&, const std::filesystem::path& dir)> read;
};

[[nodiscard]] const std::vector<Part>& parts();

/// A command as a person would type it: programs by name, paths under the checkout relative to it.
[[nodiscard]] std::string describe(const Command& c, const Context& ctx);

struct PartRun {
  bool skipped = false;
  std::string skipReason;
  double wallSeconds = 0;
  PartOutput output;
};

/// Runs the part's commands in `dir` (created; each command's stdout and stderr appended to dir/log.txt), then
/// reads their output. Errors: a program missing, a command failing (its exit status and the log's last lines), the
/// reader's error. Every stage table is validated and its command filled in when the reader left it empty.
[[nodiscard]] Result<PartRun> runPart(const Part& part, const Context& ctx, const std::filesystem::path& dir);

}  // namespace facelight::report
