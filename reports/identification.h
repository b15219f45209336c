#pragma once
// The identification pipeline of `vnmpc identify` and `vnmpc demo`, on filtered recordings:
// LSMI, the automatic model error, SIVIA on the IDM rows with the exact polytope hull, output
// error on the angles, and their results as sivia.json, lsmi.json, Table 1 (Markdown, CSV) and
// paving figures.

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "filters/derivative_pipeline.h"
#include "filters/recording.h"
#include "identify/idm_data.h"
#include "identify/integral_rows.h"
#include "identify/lsmi.h"
#include "identify/output_error.h"
#include "identify/polytope_hull.h"
#include "identify/sivia.h"

namespace vnmpc::reports {

struct IdentificationSettings {
  std::string method = "both";  ///< oe | idm | both
  bool auto_error = true;       ///< model error: the smallest consistent one times `margin`
  std::vector<double> model_error{0.002, 0.0005};  ///< given (N*m), when not auto
  double margin = 1.5;
  /// Output error's model-error torques free to vary within each sample period (any function
  /// within the bounds) instead of held per period (pendulum_oe_problem's `varying`).
  bool varying_model_error = false;
  std::string contractor = "lp";
  SiviaOptions sivia;
  OutputErrorOptions oe;
  /// The equations of motion integrated against tent kernels (identify/integral_rows.h), joined
  /// to the IDM rows after least squares; no windows: none.
  IntegralRowOptions integral;
};

struct IdentificationResult {
  IdmData data;
  LsmiResult lsmi;
  Paving paving;
  SiviaSummary summary;
  ParamBox idm_hull, exact, oe_box, hull;  ///< hull: the answer (empty: inconsistent)
  OutputErrorSummary oe_summary;
  bool oe_ran = false;
  std::string oe_note;
  std::vector<double> model_error, needed, oe_error;
  /// The disturbance torques for tubes of the box (N*m): the largest allowance it was
  /// identified under (IDM, output error, integrated rows).
  std::vector<double> tube_error;
  /// The same for recordings whose filtered bounds the recorded input refutes: the held-input
  /// rows' allowance on top (equal to tube_error where there are none).
  std::vector<double> tube_error_held;
  /// The rows of the equations of motion that can cut `hull` (identify/polytope_hull.h): the
  /// identified set is the parameters of `hull` that satisfy them.
  std::vector<LinearConstraint> constraints;
  /// sivia.json without the constraints' rows (sivia_text() writes them in, one per line).
  nlohmann::json sivia_json, lsmi_json;
  std::string table1_md, table1_csv;
  std::vector<std::pair<std::string, std::vector<unsigned char>>> figures;
  int integral_rows = 0;  ///< integrated rows among data.rows
  /// Their automatic allowance (N*m, arm and pendulum; empty: none) and the centres' smallest.
  IntegralAllowance integral_allowance, integral_centres;
  /// The held-input windows' arm rows (IntegralRowOptions::held_rows): what they gave, and their
  /// own automatic allowance (N*m, arm and pendulum; empty: none) and its centres' smallest.
  HeldRowsReport held;
  IntegralAllowance held_allowance, held_centres;
  double seconds = 0.0;
};

/// Runs the pipeline on recordings and their filtered estimates (same order) with the prior box.
/// `progress` (may be empty) gets one line per step.
IdentificationResult identify_pendulum(
    const std::vector<Recording>& recordings, const std::vector<DerivativeEstimate>& estimates,
    const ParamBox& prior, IdentificationSettings s,
    const std::function<void(const std::string&)>& progress = {});

/// The text of sivia.json: `sj` (r.sivia_json, perhaps amended) with r.constraints' rows, one
/// row per line.
std::string sivia_text(const IdentificationResult& r, const nlohmann::json& sj);

/// Why the answer is empty, for the "inconsistent" message (empty string if it is not).
std::string inconsistency(const IdentificationResult& r);

}  // namespace vnmpc::reports
