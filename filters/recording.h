#pragma once
// Recordings (SPEC §7): a CSV with a header, SI units, columns t (s), y1, y3 (rad) and the
// input column of the actuator (tau N·m, u rad/s motor speed, or voltage V), with an optional
// JSON sidecar REC.meta.json:
//
//   {"encoder_cpr": 8192,            counts per revolution of both encoders
//    "encoder_cpr_y1": 8192, "encoder_cpr_y3": 8192,   (per joint, optional)
//    "encoder_convention": "unknown",  unknown | floor | nearest (see EncoderConvention)
//    "reading_error": 0,             extra error of a recorded angle beyond one count (rad),
//                                    e.g. 5e-7 for angles rounded to 6 decimals
//    "time_uncertainty": 0,          time-stamp uncertainty (s)
//    "input_uncertainty": 0,         half-width of the input's uncertainty (input units)
//    "actuator": "torque",           torque | motor-speed | voltage
//    "kt": 0.042, "km": 0.042, "rm": 8.4}     DC-motor constants for "voltage"
//
// An encoder angle is taken to lie within one full count of the reading (the sound default when
// the counter's convention is unknown: SPEC §2).

#include <string>
#include <vector>

#include "model/interval.h"

namespace vnmpc {

enum class ActuatorKind { kTorque, kMotorSpeed, kVoltage };

/// How an encoder count relates to the true angle: unknown (within one count either side, the
/// sound default), floor (true angle in [reading, reading + step)), nearest (within half a step).
enum class EncoderConvention { kUnknown, kFloor, kNearest };
std::string to_string(EncoderConvention c);
EncoderConvention parse_encoder_convention(const std::string& name);
std::string to_string(ActuatorKind kind);
/// Throws std::invalid_argument listing the accepted names.
ActuatorKind parse_actuator(const std::string& name);

/// The fewest counts per revolution an encoder may state (a quadrature encoder of one line).
inline constexpr double kMinEncoderCpr = 4.0;

struct RecordingMeta {
  double encoder_cpr_y1 = 8192.0;
  double encoder_cpr_y3 = 8192.0;
  double reading_error = 0.0;
  EncoderConvention convention = EncoderConvention::kUnknown;
  double time_uncertainty = 0.0;
  double input_uncertainty = 0.0;
  ActuatorKind actuator = ActuatorKind::kTorque;
  double kt = 0.042, km = 0.042, rm = 8.4;  // DC motor (voltage actuator)

  /// Bound of |true angle - (reading + angle_offset)| for each joint (rad): one count (unknown
  /// convention) or half a count (floor, nearest), plus reading_error.
  double angle_error_y1() const;
  double angle_error_y3() const;
  /// What to add to a reading to centre the error interval (half a count for floor).
  double angle_offset_y1() const;
  double angle_offset_y3() const;
};

/// The torque on the arm (N·m) for a recorded input: `torque` directly; `voltage` through the DC
/// motor, kt (V - km dy1) / Rm, on the interval arm speed; `motor-speed` through the paper's eq.
/// (3), tau = Nm Ng eta_m eta_g (u0 - u) / Rv with u0 = 11700 rpm, Rv = 34000 rpm/(N·m), u in
/// rad/s. Non-representable constants enter as intervals.
Interval actuator_torque(const RecordingMeta& meta, const Interval& input,
                         const Interval& arm_speed);

struct Recording {
  std::string source;
  std::vector<double> t, y1, y3, input;
  RecordingMeta meta;
  /// Row numbers (1-based lines) of each sample, for messages.
  std::vector<int> lines;
};

/// No recording holds a number above this in magnitude (a time, an angle or an input; 1e15 rad
/// is 1.6e14 turns). The readers refuse one: past it the filters' sums and least squares'
/// squared residuals could overflow to infinity.
inline constexpr double kRecordingMaxAbs = 1e15;

/// Reads a SPEC §7 recording (and REC.meta.json next to it, if present). Throws CsvError /
/// std::invalid_argument with "file:line:column: what" for every malformed input, including
/// time not increasing and a number above kRecordingMaxAbs in magnitude.
Recording read_recording(const std::string& path);

/// Imports a Quanser QUBE-Servo 2 file of shared/data/qube-servo2 (no header; columns voltage,
/// theta, alpha, timestamp, thetad, alphad). y1 = -theta, y3 = pi - alpha (hanging = 0; the
/// signs are the ones for which the positive voltage drives y1 forward, checked from the data by
/// the identification), input = voltage; 2048 counts/rev, angles rounded to 1e-6 rad
/// (reading_error 5e-7).
Recording import_qube_servo2(const std::string& path);

/// Reads with the named format ("spec" or "qube-servo2").
Recording load_recording(const std::string& path, const std::string& format);

/// Contiguous runs of a recording with a uniform sampling interval: [begin, end) index pairs.
/// A new segment starts wherever an interval differs from the median interval by more than
/// `tolerance` (relative) and by more than `jitter_allowance` (s): an interval between two
/// samples each time-stamped within e of its true time departs by up to 2e, which the declared
/// time uncertainty already covers, so callers pass 2e there.
std::vector<std::pair<int, int>> uniform_segments(const std::vector<double>& t,
                                                  double tolerance = 0.02,
                                                  double jitter_allowance = 0.0);

}  // namespace vnmpc
