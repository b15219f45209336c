#include "filters/recording.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "filters/csv_table.h"
#include "model/parameter_set.h"

namespace vnmpc {

std::string to_string(ActuatorKind kind) {
  switch (kind) {
    case ActuatorKind::kTorque:
      return "torque";
    case ActuatorKind::kMotorSpeed:
      return "motor-speed";
    case ActuatorKind::kVoltage:
      return "voltage";
  }
  return "?";
}

ActuatorKind parse_actuator(const std::string& name) {
  if (name == "torque") return ActuatorKind::kTorque;
  if (name == "motor-speed") return ActuatorKind::kMotorSpeed;
  if (name == "voltage") return ActuatorKind::kVoltage;
  throw std::invalid_argument("expected actuator torque, motor-speed or voltage, got '" + name +
                              "'");
}

std::string to_string(EncoderConvention c) {
  switch (c) {
    case EncoderConvention::kUnknown:
      return "unknown";
    case EncoderConvention::kFloor:
      return "floor";
    case EncoderConvention::kNearest:
      return "nearest";
  }
  return "?";
}

EncoderConvention parse_encoder_convention(const std::string& name) {
  if (name == "unknown") return EncoderConvention::kUnknown;
  if (name == "floor") return EncoderConvention::kFloor;
  if (name == "nearest") return EncoderConvention::kNearest;
  throw std::invalid_argument("expected encoder_convention unknown, floor or nearest, got '" +
                              name + "'");
}

namespace {
double count_error(double cpr, EncoderConvention c) {
  const double step = 2 * std::numbers::pi / cpr;
  return c == EncoderConvention::kUnknown ? step : 0.5 * step;
}
double count_offset(double cpr, EncoderConvention c) {
  return c == EncoderConvention::kFloor ? std::numbers::pi / cpr : 0.0;
}
}  // namespace

double RecordingMeta::angle_error_y1() const {
  return count_error(encoder_cpr_y1, convention) + reading_error;
}
double RecordingMeta::angle_error_y3() const {
  return count_error(encoder_cpr_y3, convention) + reading_error;
}
double RecordingMeta::angle_offset_y1() const { return count_offset(encoder_cpr_y1, convention); }
double RecordingMeta::angle_offset_y3() const { return count_offset(encoder_cpr_y3, convention); }

Interval actuator_torque(const RecordingMeta& meta, const Interval& input,
                         const Interval& arm_speed) {
  switch (meta.actuator) {
    case ActuatorKind::kTorque:
      return input;
    case ActuatorKind::kVoltage:
      return Interval(meta.kt) * (input - Interval(meta.km) * arm_speed) / Interval(meta.rm);
    case ActuatorKind::kMotorSpeed: {
      const Interval gain = Interval::decimal("5.2") * Interval(5.0) * Interval::decimal("0.906") *
                            Interval::decimal("0.9");
      const Interval rpm = Interval(2.0) * pi() / Interval(60.0);
      return gain * (Interval(11700.0) * rpm - input) / (Interval(34000.0) * rpm);
    }
  }
  return input;
}

namespace {

std::string input_column(ActuatorKind kind) {
  switch (kind) {
    case ActuatorKind::kTorque:
      return "tau";
    case ActuatorKind::kMotorSpeed:
      return "u";
    case ActuatorKind::kVoltage:
      return "voltage";
  }
  return "tau";
}

void check_times(const Recording& r, const std::string& source) {
  for (std::size_t i = 1; i < r.t.size(); ++i) {
    if (!(r.t[i] > r.t[i - 1])) {
      throw CsvError(source + ":" + std::to_string(r.lines[i]) + ":1: time not increasing (" +
                     std::to_string(r.t[i - 1]) + " then " + std::to_string(r.t[i]) + ")");
    }
  }
  if (r.t.size() < 2) throw CsvError(source + ":1:1: expected at least two samples");
}

RecordingMeta read_meta(const std::string& path) {
  RecordingMeta meta;
  std::ifstream in(path, std::ios::binary);
  if (!in) return meta;
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const auto [line, col] = line_column(text, e.byte == 0 ? 0 : e.byte - 1);
    throw CsvError(path + ":" + std::to_string(line) + ":" + std::to_string(col) +
                   ": not valid JSON");
  } catch (const nlohmann::json::out_of_range& e) {  // a number outside double's range
    const auto [line, col] = line_column(text, json_overflow_offset(text, e.what()));
    throw CsvError(path + ":" + std::to_string(line) + ":" + std::to_string(col) +
                   ": expected a number within double's range");
  }
  if (!j.is_object()) throw CsvError(path + ":1:1: expected a JSON object");
  // "file:line:column: " of a key's value (its first occurrence in the text; the sidecar is flat).
  auto where = [&](const std::string& key) {
    std::size_t at = text.find('"' + key + '"');
    if (at != std::string::npos) {
      at = text.find(':', at + key.size() + 2);
      if (at != std::string::npos) at = text.find_first_not_of(" \t\r\n", at + 1);
    }
    const auto [line, col] = line_column(text, at == std::string::npos ? 0 : at);
    return path + ":" + std::to_string(line) + ":" + std::to_string(col) + ": ";
  };
  enum class Least { kZero, kAboveZero, kCounts };  // >= 0, > 0, >= kMinEncoderCpr
  auto number = [&](const char* key, double& out, Least least) {
    if (!j.contains(key)) return;
    if (!j[key].is_number()) throw CsvError(where(key) + "expected a number for \"" + key + "\"");
    const double v = j[key].get<double>();
    const bool ok = std::isfinite(v) && (least == Least::kZero        ? v >= 0
                                         : least == Least::kAboveZero ? v > 0
                                                                      : v >= kMinEncoderCpr);
    if (!ok) {
      const char* what = least == Least::kZero        ? "a non-negative"
                         : least == Least::kAboveZero ? "a positive"
                                                      : "at least 4 counts per revolution for";
      throw CsvError(where(key) + "expected " + what + " \"" + key + "\"");
    }
    out = v;
  };
  double cpr = 0.0;
  number("encoder_cpr", cpr, Least::kCounts);
  if (cpr > 0) meta.encoder_cpr_y1 = meta.encoder_cpr_y3 = cpr;
  number("encoder_cpr_y1", meta.encoder_cpr_y1, Least::kCounts);
  number("encoder_cpr_y3", meta.encoder_cpr_y3, Least::kCounts);
  number("reading_error", meta.reading_error, Least::kZero);
  number("time_uncertainty", meta.time_uncertainty, Least::kZero);
  number("input_uncertainty", meta.input_uncertainty, Least::kZero);
  number("kt", meta.kt, Least::kAboveZero);
  number("km", meta.km, Least::kZero);
  number("rm", meta.rm, Least::kAboveZero);
  if (j.contains("encoder_convention")) {
    if (!j["encoder_convention"].is_string())
      throw CsvError(where("encoder_convention") + "expected a string for \"encoder_convention\"");
    try {
      meta.convention = parse_encoder_convention(j["encoder_convention"].get<std::string>());
    } catch (const std::invalid_argument& e) {
      throw CsvError(where("encoder_convention") + e.what());
    }
  }
  if (j.contains("actuator")) {
    if (!j["actuator"].is_string())
      throw CsvError(where("actuator") + "expected a string for \"actuator\"");
    try {
      meta.actuator = parse_actuator(j["actuator"].get<std::string>());
    } catch (const std::invalid_argument& e) {
      throw CsvError(where("actuator") + e.what());
    }
  }
  return meta;
}

}  // namespace

Recording read_recording(const std::string& path) {
  Recording r;
  r.source = path;
  std::string meta_path = path;
  if (meta_path.size() > 4 && meta_path.substr(meta_path.size() - 4) == ".csv") {
    meta_path = meta_path.substr(0, meta_path.size() - 4);
  }
  r.meta = read_meta(meta_path + ".meta.json");
  const CsvTable table = read_csv(path, true, kRecordingMaxAbs);
  const int ct = table.require("t"), c1 = table.require("y1"), c3 = table.require("y3");
  const int cu = table.require(input_column(r.meta.actuator));
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    r.t.push_back(table.rows[i][ct]);
    r.y1.push_back(table.rows[i][c1]);
    r.y3.push_back(table.rows[i][c3]);
    r.input.push_back(table.rows[i][cu]);
    r.lines.push_back(table.lines[i]);
  }
  check_times(r, path);
  return r;
}

Recording import_qube_servo2(const std::string& path) {
  const CsvTable table = read_csv(path, false, kRecordingMaxAbs);
  if (table.columns.size() != 6) {
    throw CsvError(
        path + ":1:1: expected 6 columns (voltage, theta, alpha, timestamp, thetad, alphad), got " +
        std::to_string(table.columns.size()));
  }
  Recording r;
  r.source = path;
  r.meta.encoder_cpr_y1 = r.meta.encoder_cpr_y3 = 2048.0;
  r.meta.reading_error = 5e-7;  // angles are written with 6 decimals
  r.meta.time_uncertainty = 1e-5;
  r.meta.actuator = ActuatorKind::kVoltage;
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    const auto& row = table.rows[i];
    r.input.push_back(row[0]);
    // Signs checked from the data: with theta and alpha as recorded, the least-squares IDM fit
    // returns every parameter negative, which is the model's symmetry (y, tau) -> (-y, -tau): the
    // recorded angles count against the motor's positive torque. Hence y1 = -theta and
    // y3 = pi - alpha (hanging = 0).
    r.y1.push_back(-row[1]);
    r.y3.push_back(std::numbers::pi - row[2]);
    r.t.push_back(row[3]);
    r.lines.push_back(table.lines[i]);
  }
  check_times(r, path);
  return r;
}

Recording load_recording(const std::string& path, const std::string& format) {
  if (format == "spec" || format.empty()) return read_recording(path);
  if (format == "qube-servo2") return import_qube_servo2(path);
  throw std::invalid_argument("expected --format spec or qube-servo2, got '" + format + "'");
}

std::vector<std::pair<int, int>> uniform_segments(const std::vector<double>& t, double tolerance,
                                                  double jitter_allowance) {
  std::vector<std::pair<int, int>> out;
  const int n = static_cast<int>(t.size());
  if (n < 2) return {{0, n}};
  std::vector<double> dt(n - 1);
  for (int i = 0; i + 1 < n; ++i) dt[i] = t[i + 1] - t[i];
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  int begin = 0;
  for (int i = 0; i + 1 < n; ++i) {
    if (std::fabs(dt[i] - median) > std::max(tolerance * median, jitter_allowance)) {
      out.emplace_back(begin, i + 1);
      begin = i + 1;
    }
  }
  out.emplace_back(begin, n);
  return out;
}

}  // namespace vnmpc
