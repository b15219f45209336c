#pragma once
// Parameter sets (SPEC §7): a box of the model's parameters, read from and written to
// {"model": "furuta-pendulum", "parameters": {"mu1": [lo, hi], ...}} (a point is [v, v]).

#include <string>
#include <string_view>
#include <vector>

#include "model/interval.h"
#include "model/ode_model.h"

namespace vnmpc {

struct ParameterSet {
  std::string model;
  std::vector<std::string> names;  ///< in the model's parameter order
  std::vector<Interval> values;    ///< one box per parameter

  /// The midpoint of every box, as point intervals.
  ParameterSet midpoint() const;
  const Interval& operator[](const std::string& name) const;
};

/// Table 1 of the paper (the built-in set `paper`); decimal bounds are enclosed outward.
ParameterSet paper_parameters();

/// Thrown for a malformed parameter file; what() is "file:line:column: what is wrong".
class ParameterFileError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Parses JSON text (`source` names it in messages) for `model`: every parameter must be
/// present exactly once, as [lo, hi] with lo <= hi, finite.
ParameterSet parse_parameter_set(std::string_view text, const std::string& source,
                                 const OdeModel& model);

/// `spec` is a built-in name (`paper`) or a JSON file path.
ParameterSet load_parameter_set(const std::string& spec, const OdeModel& model);

/// JSON text in the SPEC §7 format, bounds printed outward.
std::string to_json(const ParameterSet& set);

}  // namespace vnmpc
