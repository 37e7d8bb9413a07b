#pragma once
// `facelight-sun accuracy`: error against run time of the cheap solar series vs NREL SPA over a year at several
// latitudes. Prints a table and writes CSV, Markdown and a PNG plot.
#include <string>
#include <vector>

namespace facelight::sun {

struct AccuracyOptions {
  int year = 2026;
  int stepMinutes = 10;
  double longitude_deg = 0;
  std::vector<double> latitudes_deg{-66.5, -45, -23.44, 0, 23.44, 45, 66.5, 80};
  std::string outDir;  ///< empty: print only
};

/// Returns the process exit code (0, or 1 with a message on stderr when an output cannot be written).
int runAccuracy(const AccuracyOptions& options);

}  // namespace facelight::sun
