#pragma once
// Text renderings of results: tube CSV files and Markdown tables.

#include <string>
#include <vector>

#include "model/ode_model.h"
#include "model/validated_integrator.h"

namespace vnmpc::reports {

/// TUBE.csv (SPEC §7): header t_lo,t_hi,<state>_lo,<state>_hi,... and one row per step with the
/// box enclosing the solution for all t in [t_lo, t_hi], then <state>_end_lo,<state>_end_hi,...:
/// the (much thinner) enclosure at t_hi; bounds printed outward.
std::string tube_csv(const OdeModel& model, const Tube& tube);

/// A Markdown table from a header and rows of cells.
std::string markdown_table(const std::vector<std::string>& header,
                           const std::vector<std::vector<std::string>>& rows);

/// A number in %.*g form.
std::string fmt(double v, int digits = 3);

}  // namespace vnmpc::reports
