#pragma once
// A synthetic pendulum plant that behaves like hardware, for recordings with a known truth.
//
// It is deliberately richer than the identification model (model/furuta_pendulum.h), whose
// rigid-body equations it reuses: each effect can be switched off, and `ideal` keeps only the
// encoder quantisation.
//  - Coulomb friction on both joints, smoothed: c_i tanh(speed / 0.01 rad/s);
//  - a first-order actuator lag (time constant lag_s) between the commanded and applied torque;
//  - bounded input noise: applied = commanded + uniform(-input_noise, input_noise);
//  - sampling jitter: the sample i is taken at i dt + uniform(-jitter, jitter), and that time
//    is recorded;
//  - 2048-line quadrature encoders, 8192 counts per revolution, floor convention.
// The true parameters are drawn uniformly inside the paper's Table 1 boxes by seed.

#include <cstdint>
#include <string>
#include <vector>

#include "filters/recording.h"

namespace vnmpc {

/// The plant's effects beyond encoder quantisation, each switchable.
enum class PlantEffect { kCoulomb, kLag, kInputNoise, kJitter };
std::string to_string(PlantEffect effect);
/// Parses "coulomb", "lag", "input-noise", "jitter"; throws std::invalid_argument otherwise.
PlantEffect parse_plant_effect(const std::string& name);

struct PlantOptions {
  std::uint64_t seed = 1;
  /// Only encoder quantisation (overrides `effects`).
  bool ideal = false;
  /// The effects switched on.
  std::vector<PlantEffect> effects{PlantEffect::kCoulomb, PlantEffect::kLag,
                                   PlantEffect::kInputNoise, PlantEffect::kJitter};
  bool has(PlantEffect e) const;
  /// Sampling rate, in [kMinFsHz, kMaxFsHz]: at the top the time stamps' jitter (1e-5 s) stays
  /// below half a period, so that they increase.
  double fs_hz = 500.0;
  static constexpr double kMinFsHz = 1.0;
  static constexpr double kMaxFsHz = 20000.0;
  double encoder_cpr = 8192.0;
  double coulomb_arm = 0.004;        ///< N·m
  double coulomb_pendulum = 0.0001;  ///< N·m
  double lag_s = 0.002;
  double input_noise = 0.002;  ///< N·m
  double jitter_s = 1e-5;
};

struct PlantTruth {
  std::vector<double> params;  ///< mu1..fv2, in the model's order
  PlantOptions options;
  std::string scenario;
  /// The true state at each recorded sample (y1..y4) and the true accelerations.
  std::vector<std::vector<double>> states;
  std::vector<double> ddy1, ddy3;
};

struct SyntheticRecording {
  Recording recording;  ///< t, y1, y3 (quantised), tau (commanded), metadata
  PlantTruth truth;
};

/// Scenario names: "identification" (rich excitation, 8 s) and the paper's "a".."d" (4 s each).
std::vector<std::string> scenario_names();

/// Generates a recording. Throws std::invalid_argument for an unknown scenario.
SyntheticRecording generate_recording(const std::string& scenario, const PlantOptions& options);

/// The sidecar (REC.meta.json) and truth (REC.truth.json) texts.
std::string meta_json(const RecordingMeta& meta);
std::string truth_json(const PlantTruth& truth);
/// The recording CSV text (t,y1,y3,tau).
std::string recording_csv(const Recording& rec);

}  // namespace vnmpc
