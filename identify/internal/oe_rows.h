#pragma once
// The rows of output-error set inversion (identify/output_error.h), exposed for the tests.

#include <vector>

#include "identify/idm_data.h"
#include "identify/output_error.h"

namespace vnmpc::internal {

struct OeWindow {
  int series = 0;
  int first = 0;  ///< first sample (the window's initial state is at it)
  int last = 0;   ///< last sample measured
};

struct OeWindowRows {
  std::vector<IdmRow> rows;  ///< rows in the parameters, equation 2 (allowance 0)
  bool completed = true;     ///< the tube reached the window's last sample
};

/// The rows of one window on the box `params`. `keep_remainder = false` drops the nuisance
/// interval E (the linearisation remainder and the inputs): unsound, for the tests' mutation.
OeWindowRows window_rows(const OeProblem& problem, const OeWindow& window,
                         const std::vector<Interval>& params, ValidatedIntegrator& integrator,
                         bool keep_remainder = true);

/// The windows of a given length over every series (non-overlapping, in order).
std::vector<OeWindow> make_windows(const OeProblem& problem, double seconds);

}  // namespace vnmpc::internal
