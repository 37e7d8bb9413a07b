#pragma once
// The stability suite's report (issue 27 §2): every test case is one or more rows of one table — component, case,
// input, reference, the error in double and in float (where the code has a float path), the criterion and the
// verdict. A row is recorded with `record` (which also fails the test when its check fails); each test case's rows
// are written, when the case ends, to $FACELIGHT_STABILITY_ROWS/<Suite>.<Case>.tsv (ctest sets it to
// build/tests/stability/rows), and `stability_test --collect ROWS OUT.md OUT.csv` joins them in the registry's order
// into the table (ctest's stability_table does, after every case: build/tests/stability/table.{md,csv}, and also to
// $FACELIGHT_STABILITY_TABLE when set). docs/stability.md carries the table.
#include <cmath>
#include <cstdio>
#include <string>

namespace facelight::stability {

struct Row {
  std::string component;  ///< the part of the code: "motion/calibration", "render/tonemap", ...
  std::string name;       ///< the case
  std::string input;      ///< what it is given
  std::string reference;  ///< what it is compared with: closed form, long double, an independent implementation
  std::string dbl;        ///< the error (or outcome) of the double path; "—" where there is none
  std::string flt;        ///< the error (or outcome) of the float path; "—" where there is none
  std::string criterion;  ///< what passes
  bool ok = false;        ///< the verdict
};

/// Records the row and fails the current test when !row.ok (naming the row).
void record(const Row& row);

/// "3.1e-15"; NaN and ±Inf spelled out.
[[nodiscard]] std::string sci(double v);
/// Not applicable: the path does not exist.
inline const std::string kNone = "—";

}  // namespace facelight::stability
