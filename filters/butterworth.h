#pragma once
// Butterworth low-pass design (analog prototype, bilinear transform with prewarping, second-order
// sections) and zero-phase filtering equal to scipy.signal.sosfiltfilt with its default odd
// padding.

#include <array>
#include <vector>

namespace vnmpc {

/// One second-order section: b0 b1 b2 a0 a1 a2 (a0 = 1), as scipy's sos rows.
using Section = std::array<double, 6>;
using Sos = std::vector<Section>;

/// Digital Butterworth low-pass of `order` (>= 1) with cut-off `cutoff_hz` (0 < cutoff < fs/2)
/// at sampling rate `fs_hz`: the same transfer function as scipy.signal.butter(order, cutoff,
/// fs=fs, output='sos'). Throws std::invalid_argument on bad arguments.
Sos butterworth_lowpass(int order, double cutoff_hz, double fs_hz);

/// Steady-state initial conditions for a unit step (scipy.signal.sosfilt_zi), n_sections x 2.
std::vector<std::array<double, 2>> sos_initial_conditions(const Sos& sos);

/// Causal filtering (direct form II transposed), `state` (n_sections x 2) updated in place.
void sos_filter(const Sos& sos, std::vector<double>& x, std::vector<std::array<double, 2>>& state);

/// The padding length scipy.signal.sosfiltfilt uses by default: 3 * (2 n_sections + 1 - m),
/// m the number of sections that are first order in both b and a.
int sosfiltfilt_padlen(const Sos& sos);

/// Forward-backward filtering with odd extension of `padlen` samples at both ends (default:
/// sosfiltfilt_padlen) and steady-state initial conditions: scipy.signal.sosfiltfilt(sos, x).
/// Throws std::invalid_argument if x has no more than padlen samples.
std::vector<double> sosfiltfilt(const Sos& sos, const std::vector<double>& x, int padlen = -1);

}  // namespace vnmpc
