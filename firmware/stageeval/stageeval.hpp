#pragma once
// facelight-stageeval: error against run time of one stage at a time, as a sweep over the stage's own knobs. Each
// sweep is a Table (one Row per setting) written as <stem>.csv and <stem>.md; the CSV's leading columns are the
// same for every stage: setting,is_default,error,error_unit,cpu_ms (then the stage's own columns).
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "facelight/core/result.hpp"

namespace facelight::stageeval {

/// smoke: tiny inputs and few repetitions (seconds; what the test runs); report: the stated sizes (<= 1 min).
enum class Size { Smoke, Report };

struct Row {
  std::string setting;  ///< a short human label, "stride=4 white=auto"; no commas (it is a CSV field)
  bool isDefault = false;
  double error = 0;  ///< the headline error
  std::string errorUnit;
  double cpuMs = 0;                                        ///< thread CPU time per call, milliseconds
  std::vector<std::pair<std::string, std::string>> extra;  ///< further columns, the same names in every row
};

struct Table {
  std::string title;
  std::vector<std::string> notes;  ///< Markdown paragraphs between the command and the table
  std::vector<Row> rows;
};

/// CPU time of the calling thread (CLOCK_THREAD_CPUTIME_ID), nanoseconds: robust to other jobs on the cores.
[[nodiscard]] double threadCpuNs();
[[nodiscard]] double median(std::vector<double> v);
/// Root mean square of the values (0 for none).
[[nodiscard]] double rms(const std::vector<double>& v);
/// The p-quantile, nearest rank (0 for none).
[[nodiscard]] double quantile(std::vector<double> v, double p);
/// %.*g: enough digits for a table, no locale.
[[nodiscard]] std::string num(double v, int digits = 4);

/// Makes `dir` (and its parents) and checks that a file can be written in it.
[[nodiscard]] Status prepareOutputDir(const std::filesystem::path& dir);
/// Writes dir/<stem>.csv and dir/<stem>.md (the .md starts with `command`).
[[nodiscard]] Status writeTable(const std::filesystem::path& dir, const std::string& stem, const std::string& command,
                                const Table& table);

struct TonemapOptions {
  Size size = Size::Report;
  std::filesystem::path probes;  ///< folder of lat-long .hdr probes; absent: skipped, said on stderr
};
/// Errors: the stage refused a frame or its parameters (a bug here or there: the inputs are checked by main).
[[nodiscard]] Result<Table> evaluateTonemap(const TonemapOptions& options);
[[nodiscard]] Result<Table> evaluatePoseFilter(Size size);

}  // namespace facelight::stageeval
