#pragma once
// Parameter sets (SPEC §7): a box of the model's parameters, read from and written to
// {"model": "furuta-pendulum", "parameters": {"mu1": [lo, hi], ...}} (a point is [v, v]),
// optionally with the interval-linear constraints that make the set smaller than its box
// ("constraints": {"rows": [[a1_lo, a1_hi, ..., ak_lo, ak_hi, b_lo, b_hi], ...]}: each row states
// that a . p + b = 0 for some a in [a] and b in [b], the parameters in the model's order).

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "model/interval.h"
#include "model/ode_model.h"

namespace vnmpc {

/// One interval-linear constraint on the parameters: a . p + b = 0 for some a in `a`, b in `b`
/// (Oettli-Prager; a model-error allowance e is folded into b as [-e, e]).
struct LinearConstraint {
  std::vector<Interval> a;  ///< one coefficient per parameter, in the model's order
  Interval b;
};

struct ParameterSet {
  std::string model;
  std::vector<std::string> names;  ///< in the model's parameter order
  std::vector<Interval> values;    ///< one box per parameter
  /// The set is the parameters of the box that satisfy every constraint (none: the whole box).
  /// identify writes the rows of the equations of motion that can cut its box.
  std::vector<LinearConstraint> constraints;

  /// The midpoint of every box, as point intervals.
  ParameterSet midpoint() const;
  const Interval& operator[](const std::string& name) const;
};

/// Table 1 of the paper (the built-in set `paper`); decimal bounds are enclosed outward.
ParameterSet paper_parameters();

/// Identification's default prior: every parameter physically non-negative and at most 10 times
/// the paper's upper bound, [0, 10 hi] (`vnmpc identify` without --prior).
std::vector<Interval> default_identification_prior();

/// Thrown for a malformed parameter file; what() is "file:line:column: what is wrong".
class ParameterFileError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The 1-based line and column of byte `offset` in `text` (for messages that name where a file
/// is at fault).
std::pair<int, int> line_column(std::string_view text, std::size_t offset);

/// Where in `text` the number lies that a JSON parser's "number overflow parsing '1e999'"
/// message names (nlohmann reports a number outside double's range with no position): the byte
/// offset of its first occurrence, or 0 if the message names none that the text holds.
std::size_t json_overflow_offset(std::string_view text, std::string_view message);

/// Parses JSON text (`source` names it in messages) for `model`: every parameter must be
/// present exactly once, as [lo, hi] with lo <= hi, finite; "constraints", if present, as
/// above (2 k + 2 finite numbers per row, each pair lo <= hi).
ParameterSet parse_parameter_set(std::string_view text, const std::string& source,
                                 const OdeModel& model);

/// `spec` is a built-in name (`paper`) or a JSON file path.
ParameterSet load_parameter_set(const std::string& spec, const OdeModel& model);

/// The same for the pendulum's models: the file's "model" picks furuta-pendulum (SPEC §2) or
/// furuta-pendulum+spring (furuta_pendulum_model); `paper` is the former's Table 1.
ParameterSet load_pendulum_parameter_set(const std::string& spec);

/// JSON text in the SPEC §7 format, bounds printed outward (constraints: the doubles themselves,
/// one row per line).
std::string to_json(const ParameterSet& set);

/// The "rows" text of constraints, one row per line at `indent` spaces (for writers that embed
/// them in a larger document).
std::string constraint_rows_json(const std::vector<LinearConstraint>& rows, int indent);

}  // namespace vnmpc
