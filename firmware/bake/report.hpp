#pragma once
// The `facelight-bake report` subcommand (report.cpp).
#include <filesystem>
#include <string>
#include <vector>

namespace facelight::bake {

struct ReportOptions {
  std::string model = "arch";
  int referenceSamples = 16384;
  int bakeSamples = 4096;
  int frames = 15;
  std::filesystem::path outDir = "docs/reports";
  /// The bands × samples sweep (prt_bake_sweep.csv): every L in sweepBands × every S in sweepSamples, baked on one
  /// thread, against a brute-force reference of sweepReferenceSamples directions; each bake's CPU time is the median
  /// of sweepRepeats bakes. The daemon's bake (kDaemonBakeBand, kDaemonBakeSamples) is always a row.
  std::vector<int> sweepBands = {1, 2, 3, 4, 5, 6};
  std::vector<int> sweepSamples = {256, 1024, 4096, 16384};
  int sweepReferenceSamples = 65536;
  int sweepRepeats = 3;
  bool sweepOnly = false;   ///< leave out the order table (prt_order_report.*)
  std::string commandLine;  ///< written at the top of prt_bake_sweep.md
};

/// What facelightd bakes its find with when it is a procedural model (daemon::BackPathSettings::bakeBand /
/// bakeSamples; its default find is column_drum): the sweep's is_default row.
inline constexpr int kDaemonBakeBand = 3;
inline constexpr int kDaemonBakeSamples = 256;

int runReport(const ReportOptions& o);

}  // namespace facelight::bake
