#include "filters/synthetic_plant.h"

#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "model/furuta_pendulum.h"
#include "model/parameter_set.h"

namespace vnmpc {

namespace {

constexpr double kPi = std::numbers::pi;

struct Scenario {
  std::vector<double> y0;
  double seconds;
  // Commanded torque as a function of time.
  std::function<double(double)> torque;
};

Scenario scenario(const std::string& name, std::mt19937_64& rng) {
  const double deg = kPi / 180.0;
  if (name == "identification") {
    // Designed for identification: a multisine on the arm, seven sines from 0.35 to 5.8 Hz with
    // Schroeder-like phases (a low crest factor), the largest at the pendulum's resonance (about
    // 1.1 Hz), faded in over 0.5 s. Over the paper's parameter boxes it swings the pendulum to
    // 1-2.8 rad (a third of the time beyond 1 rad at the box midpoint, where sin y3 and cos y3
    // separate mu1 from mu2 and mu3), keeps |y1| < 3 rad, |y2| < 17 rad/s, |y3| < pi, |y4| < 16
    // rad/s and |tau| < 0.75 N*m: inside SPEC §6's limits, and smooth (no torque steps, which
    // no filter follows). The phases are fixed, so the seed only draws the parameters.
    (void)rng;
    return {{0.0, 0.0, 0.0, 0.0}, 8.0, [](double t) {
              constexpr double f[] = {0.35, 0.75, 1.1, 1.6, 2.5, 3.9, 5.8};
              constexpr double a[] = {0.08, 0.15, 0.25, 0.15, 0.15, 0.12, 0.12};
              double v = 0.0;
              for (int k = 0; k < 7; ++k)
                v += a[k] * std::sin(2 * kPi * f[k] * t + kPi * (k + 1) * k / 7.0);
              return std::min(1.0, t / 0.5) * v;
            }};
  }
  if (name == "a") return {{0.0, 0.0, -100 * deg, 0.0}, 4.0, [](double) { return 0.0; }};
  if (name == "b") return {{0.0, 0.0, 50 * deg, 0.0}, 4.0, [](double) { return 0.0; }};
  if (name == "c") return {{0.0, 0.0, -90 * deg, 0.0}, 4.0, [](double) { return 0.05; }};
  if (name == "d") return {{0.0, 0.0, -45 * deg, 0.0}, 4.0, [](double) { return -0.05; }};
  throw std::invalid_argument("expected scenario identification, a, b, c or d, got '" + name + "'");
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

std::string to_string(PlantEffect effect) {
  switch (effect) {
    case PlantEffect::kCoulomb:
      return "coulomb";
    case PlantEffect::kLag:
      return "lag";
    case PlantEffect::kInputNoise:
      return "input-noise";
    case PlantEffect::kJitter:
      return "jitter";
  }
  return "?";
}

PlantEffect parse_plant_effect(const std::string& name) {
  for (PlantEffect e :
       {PlantEffect::kCoulomb, PlantEffect::kLag, PlantEffect::kInputNoise, PlantEffect::kJitter}) {
    if (to_string(e) == name) return e;
  }
  throw std::invalid_argument("expected an effect coulomb, lag, input-noise or jitter, got '" +
                              name + "'");
}

bool PlantOptions::has(PlantEffect e) const {
  return !ideal && std::find(effects.begin(), effects.end(), e) != effects.end();
}

std::vector<std::string> scenario_names() { return {"identification", "a", "b", "c", "d"}; }

SyntheticRecording generate_recording(const std::string& name, const PlantOptions& o) {
  if (!(o.fs_hz >= PlantOptions::kMinFsHz && o.fs_hz <= PlantOptions::kMaxFsHz)) {
    throw std::invalid_argument("expected a sampling rate in [1, 20000] Hz");
  }
  std::mt19937_64 rng(o.seed);
  const Scenario sc = scenario(name, rng);
  SyntheticRecording out;
  PlantTruth& truth = out.truth;
  truth.options = o;
  truth.scenario = name;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const auto& box : paper_parameters().values)
    truth.params.push_back(box.lo() + unit(rng) * (box.hi() - box.lo()));
  const bool coulomb = o.has(PlantEffect::kCoulomb);
  const double c1 = coulomb ? o.coulomb_arm : 0.0, c2 = coulomb ? o.coulomb_pendulum : 0.0;
  const double noise = o.has(PlantEffect::kInputNoise) ? o.input_noise : 0.0;
  const double jitter = o.has(PlantEffect::kJitter) ? o.jitter_s : 0.0;
  const bool lag = o.has(PlantEffect::kLag) && o.lag_s > 0.0;
  const std::vector<double>& p = truth.params;

  // The model's rigid-body equations M [ddy1; ddy3] = R, with the plant's Coulomb torques added
  // to R and the applied torque taken from the lag state.
  auto plant_rhs = [&](const std::vector<double>& x, std::vector<double>& dx, double applied) {
    const double u[1] = {lag ? x[4] : applied};
    double m[3], r[2];
    FurutaPendulumDynamics::mechanics(x.data(), u, p.data(), m, r);
    r[0] -= c1 * std::tanh(x[1] / 0.01);
    r[1] -= c2 * std::tanh(x[3] / 0.01);
    const double det = m[2] * m[0] - m[1] * m[1];
    dx.assign(x.size(), 0.0);
    dx[0] = x[1];
    dx[1] = (m[2] * r[0] - m[1] * r[1]) / det;
    dx[2] = x[3];
    dx[3] = (m[0] * r[1] - m[1] * r[0]) / det;
    if (lag) dx[4] = (applied - x[4]) / o.lag_s;
  };

  namespace odeint = boost::numeric::odeint;
  using State = std::vector<double>;
  State x = sc.y0;
  if (lag) x.push_back(sc.torque(0.0));
  const double dt = 1.0 / o.fs_hz;
  const int n = static_cast<int>(std::lround(sc.seconds * o.fs_hz)) + 1;
  const double step = 2 * kPi / o.encoder_cpr;
  std::uniform_real_distribution<double> jit(-1.0, 1.0);
  Recording& rec = out.recording;
  rec.source = name;
  // Sample times (jittered), then per sample: record, and hold the command (plus its noise)
  // until the next sample.
  std::vector<double> times(n);
  for (int i = 0; i < n; ++i) times[i] = i == 0 ? 0.0 : i * dt + jitter * jit(rng);
  for (int i = 0; i < n; ++i) {
    const double ti = times[i];
    const double command = sc.torque(ti);
    const double applied = command + noise * jit(rng);
    rec.t.push_back(ti);
    rec.y1.push_back(std::floor(x[0] / step) * step);
    rec.y3.push_back(std::floor(x[2] / step) * step);
    rec.input.push_back(command);
    rec.lines.push_back(i + 2);
    truth.states.push_back({x[0], x[1], x[2], x[3]});
    State dx;
    plant_rhs(x, dx, applied);
    truth.ddy1.push_back(dx[1]);
    truth.ddy3.push_back(dx[3]);
    if (i + 1 < n) {
      auto rhs = [&](const State& s, State& ds, double) { plant_rhs(s, ds, applied); };
      odeint::integrate_adaptive(
          odeint::make_controlled(1e-12, 1e-12, odeint::runge_kutta_dopri5<State>()), rhs, x, ti,
          times[i + 1], 1e-4);
    }
  }
  rec.meta.encoder_cpr_y1 = rec.meta.encoder_cpr_y3 = o.encoder_cpr;
  rec.meta.convention = EncoderConvention::kFloor;
  rec.meta.time_uncertainty = jitter;
  rec.meta.input_uncertainty = noise;
  rec.meta.actuator = ActuatorKind::kTorque;
  return out;
}

std::string meta_json(const RecordingMeta& m) {
  std::ostringstream out;
  out << "{\n  \"encoder_cpr_y1\": " << num(m.encoder_cpr_y1)
      << ",\n  \"encoder_cpr_y3\": " << num(m.encoder_cpr_y3) << ",\n  \"encoder_convention\": \""
      << to_string(m.convention) << "\""
      << ",\n  \"reading_error\": " << num(m.reading_error)
      << ",\n  \"time_uncertainty\": " << num(m.time_uncertainty)
      << ",\n  \"input_uncertainty\": " << num(m.input_uncertainty) << ",\n  \"actuator\": \""
      << to_string(m.actuator) << "\"\n}\n";
  return out.str();
}

std::string truth_json(const PlantTruth& t) {
  const char* names[] = {"mu1", "mu2", "mu3", "mu4", "mug", "fv1", "fv2"};
  std::ostringstream out;
  out << "{\n  \"model\": \"furuta-pendulum\",\n  \"scenario\": \"" << t.scenario
      << "\",\n  \"seed\": " << t.options.seed
      << ",\n  \"ideal\": " << (t.options.ideal ? "true" : "false") << ",\n  \"parameters\": {";
  for (std::size_t i = 0; i < t.params.size(); ++i) {
    out << (i ? ", " : "") << "\"" << names[i] << "\": [" << num(t.params[i]) << ", "
        << num(t.params[i]) << "]";
  }
  const PlantOptions& o = t.options;
  const bool coulomb = o.has(PlantEffect::kCoulomb);
  out << "},\n  \"effects\": {\"coulomb_arm\": " << num(coulomb ? o.coulomb_arm : 0.0)
      << ", \"coulomb_pendulum\": " << num(coulomb ? o.coulomb_pendulum : 0.0)
      << ", \"lag_s\": " << num(o.has(PlantEffect::kLag) ? o.lag_s : 0.0)
      << ", \"input_noise\": " << num(o.has(PlantEffect::kInputNoise) ? o.input_noise : 0.0)
      << ", \"jitter_s\": " << num(o.has(PlantEffect::kJitter) ? o.jitter_s : 0.0)
      << ", \"encoder_cpr\": " << num(t.options.encoder_cpr)
      << ", \"fs_hz\": " << num(t.options.fs_hz) << "}\n}\n";
  return out.str();
}

std::string recording_csv(const Recording& rec) {
  std::ostringstream out;
  out << "t,y1,y3,tau\n";
  for (std::size_t i = 0; i < rec.t.size(); ++i) {
    out << num(rec.t[i]) << ',' << num(rec.y1[i]) << ',' << num(rec.y3[i]) << ','
        << num(rec.input[i]) << '\n';
  }
  return out.str();
}

}  // namespace vnmpc
