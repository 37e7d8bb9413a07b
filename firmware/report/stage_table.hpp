#pragma once
// One stage's error against run time, in the report's common shape (facelight-report, docs/report.md): the stage's
// settings, each with its headline error and its CPU time per call on one core, the shipped default marked; the
// Pareto front over (time, error); and the CSV reader the parts' outputs are read with.
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "facelight/core/result.hpp"

namespace facelight::report {

/// A CSV file as read: the header's names and the rows' fields (RFC 4180: fields in double quotes may hold commas
/// and doubled quotes). Every row has the header's number of fields.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  /// The column called `name`, or an error naming the file's columns (the output "no longer parses").
  [[nodiscard]] Result<std::size_t> column(std::string_view name) const;
};

/// Errors: no header, a row with another number of fields than the header, an unterminated quote; `where` names the
/// file in the message, with the line.
[[nodiscard]] Result<Csv> parseCsv(std::string_view text, const std::string& where);
[[nodiscard]] Result<Csv> readCsv(const std::filesystem::path& file);
/// A number as a part's CSV writes it; an error (naming `what`) for an empty, partial or non-numeric field.
[[nodiscard]] Result<double> parseNumber(std::string_view field, const std::string& what);

struct Point {
  std::string setting;  ///< short label, e.g. "L=3 samples=4096"
  double error = 0;     ///< the stage's headline error (lower is better), in StageTable::errorLabel's unit
  double cpuMs = 0;     ///< CPU time per call on one core, milliseconds
  bool isDefault = false;
};

struct StageTable {
  std::string id;          ///< file stem: <id>.csv, <id>.png
  std::string title;       ///< "Face detection: detector x pre-processing"
  std::string knobs;       ///< what was swept
  std::string errorLabel;  ///< "missed faces, %"
  std::string timeLabel = "CPU ms per frame";
  std::string command;  ///< the command that made the numbers, as a person would type it
  std::string note;     ///< the input and its size, and anything a reader must know to read the numbers
  std::vector<Point> points;
};

/// Non-dominated points: no other point is at most as slow and at most as wrong with one of the two strictly
/// better. Ties (equal time and error) are both on the front. Index-aligned with `points`.
[[nodiscard]] std::vector<bool> paretoFront(const std::vector<Point>& points);

/// At least one point, exactly one default, finite errors and finite non-negative times, unique settings.
[[nodiscard]] Status validate(const StageTable& table);

/// `setting,is_default,on_front,error,cpu_ms` (the report's CSV of one stage).
[[nodiscard]] std::string toCsv(const StageTable& table);
/// A Markdown section: title, knobs, command, note, the table (front rows marked ◆, the default in bold), a line
/// on where the default sits against the front, and the picture.
[[nodiscard]] std::string toMarkdown(const StageTable& table, const std::string& pngName);
/// The default's standing in words: "on the Pareto front" or "dominated by <setting> (error e at t ms)".
[[nodiscard]] std::string defaultStanding(const StageTable& table);
/// Error against CPU time (log axis when the times span more than 20x), the front joined in green, every point
/// labelled, the shipped default circled. False when the PNG cannot be written.
[[nodiscard]] bool writePlot(const StageTable& table, const std::filesystem::path& png);

}  // namespace facelight::report
