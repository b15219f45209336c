#pragma once
// The paper's §2.3 pipeline: low-pass the encoder angles (Butterworth, zero phase), then
// differentiate twice with a Parks-McClellan FIR differentiator (zero phase), for both joints;
// every estimate carries a bound.
//
// The bound of each sample is the sum of
//  - the quantisation part, rigorous: the reading error |e_j| <= delta (one count plus the
//    recording's rounding) passes through the linear filter chain with gain sum_j |g_ij|; far
//    from the ends the rows g_ij are the chain's impulse response, so the bound is
//    delta * ||g||_1 (plus 2e-4 ||g||_1 max|x| for the impulse response's truncated tails);
//  - a declared approximation allowance for the filters' own bias on the true signal:
//    rel * max |estimate| over +-window samples + abs. Assumption: the true motion's spectrum
//    lies below signal_hz (default cutoff / 2), where the Butterworth's gain deviation is below
//    (signal/cutoff)^(2 order) and the differentiator's relative ripple is its design error.
//    The defaults were checked on synthetic recordings (tests/filters).
//
// Ends: samples closer to a segment end than the filters' support (impulse response tail below
// 1e-6 of its mass, plus the differentiators' half lengths) are dropped, and counted.
// Non-uniform time stamps: the recording is split where an interval departs from the median by
// more than 2 %, and each segment is filtered on its own.

#include <algorithm>
#include <string>
#include <vector>

#include "filters/butterworth.h"
#include "filters/recording.h"
#include "model/interval.h"

namespace vnmpc {

struct DerivativePipelineOptions {
  int butter_order = 8;
  /// Butterworth cut-off (Hz); 0: automatic, min(fs / 5, 15 Hz) raised by steps of 1.25 while
  /// the readings refute it (BandCheck), then one step more as a margin (the check only sees
  /// misses beyond the reading's own interval), at most 0.4 fs. A given cut-off is used as is.
  double cutoff_hz = 0.0;
  /// Differentiator taps (odd; 0: auto) and band edges (Hz); 0: pass = cutoff, stop = min(2.5
  /// cutoff, 0.45 fs). Auto is the odd number nearest 6 fs / (stop - pass), in 31..301 (the
  /// nearest length whose Remez exchange converges): the transition band must hold enough taps
  /// for the passband to be a derivative. With a
  /// fixed 31 taps the passband gain was 2.1 % too high at 1 kHz and 1.9 % at 2 kHz (speeds 2 %,
  /// accelerations 4 % too large, inertias 4-5 % too low); with auto the gain on a 1-3 Hz
  /// motion is within 1e-4 (dq) and 4e-4 (ddq) of 1 from 100 Hz to 2 kHz.
  int numtaps = 0;
  double pass_hz = 0.0;
  double stop_hz = 0.0;
  /// Declared approximation allowance (see the header comment). Relative parts for q, dq, ddq.
  double rel_q = 1e-4, rel_dq = 0.01, rel_ddq = 0.04;
  double abs_q = 0.0, abs_dq = 0.0, abs_ddq = 0.0;
  /// Half-window (s) of the local maximum used by the relative allowance; 0: 1 / signal band.
  double window_s = 0.0;
  /// Relative tolerance on sampling intervals before a recording is split.
  double interval_tolerance = 0.02;

  std::string validate() const;
};

/// The data's own check of the band assumption: the true angle lies within the reading's error
/// interval, so a sample whose q bound misses that interval proves the bound wrong there (a
/// cut-off too low for the motion, or a glitch). The check cannot prove the assumption; it only
/// catches misses.
struct BandCheck {
  int refuted = 0;          ///< samples whose q bound misses the reading's interval
  int worst = -1;           ///< index (into the estimate's samples) of the widest miss
  double worst_miss = 0.0;  ///< the gap between the two intervals there (rad)
};

/// The recorded input's check of the acceleration bounds. The arm's acceleration follows the
/// torque directly (M ddq = tau + terms of the angles and speeds), so an input with content above
/// the band refutes the band assumption of ddq even where the angles pass BandCheck (they are
/// the acceleration integrated twice): a white-noise voltage held per sample at 500 Hz gave
/// acceleration bounds that excluded the true parameters by 1.7x in mu2. The check runs the ddq
/// chain on the input's exact double integral (held values) and counts the samples where the
/// result, widened by the ddq bound's own allowance (rel_ddq x its local maximum + abs_ddq),
/// misses the hull of the two held values at that instant. Like BandCheck it only catches misses.
struct InputCheck {
  int refuted = 0;          ///< samples where the input refutes the acceleration bounds
  double worst_miss = 0.0;  ///< the widest miss, in input units
  double scale = 0.0;       ///< the largest |input| (for messages)
  /// Per kept sample (DerivativeEstimate::t): 1 where refuted.
  std::vector<unsigned char> at;
  /// The same for the speed bounds: the input's single integral (exact at t_i) against the dq
  /// chain on its double integral, widened by rel_dq x the local maximum + abs_dq.
  int refuted_dq = 0;
  double worst_miss_dq = 0.0;  ///< in input units x s
  std::vector<unsigned char> at_dq;
  /// Whether the speed bounds of kept sample k stand (the input did not refute them), and the
  /// speed and acceleration bounds both. Consumers leave the others out: the IDM rows, the
  /// integrated rows' windows, and output error's and coverage's tube starts.
  bool speed_ok(std::size_t k) const { return at_dq.empty() || at_dq[k] == 0; }
  bool acceleration_ok(std::size_t k) const { return speed_ok(k) && (at.empty() || at[k] == 0); }
  /// The samples whose speed or acceleration bounds do not stand (misses and their neighbours).
  std::size_t unheld() const {
    std::size_t count = 0;
    for (std::size_t k = 0; k < std::max(at.size(), at_dq.size()); ++k)
      count += acceleration_ok(k) ? 0 : 1;
    return count;
  }
};

struct JointEstimate {
  std::vector<Interval> q, dq, ddq;
  BandCheck check;
};

struct DerivativeEstimate {
  std::vector<double> t;   ///< times of the kept samples
  std::vector<int> index;  ///< their indices in the recording
  JointEstimate y1, y3;
  std::vector<Interval> input;  ///< the recorded input with its uncertainty
  InputCheck input_check;
  int dropped = 0;         ///< samples dropped near segment ends
  int segments = 0;        ///< uniform segments filtered
  double fs = 0.0;         ///< sampling rate (Hz) of the (first) segment
  double cutoff_hz = 0.0;  ///< the Butterworth cut-off used there (Hz)
  /// Automatic cut-offs the readings refuted before `cutoff_hz` was chosen (Hz), in order.
  std::vector<double> refuted_cutoffs;
  /// Quantisation gains ||g||_1 of q, dq, ddq (dimensionless, 1/s, 1/s^2).
  double gain_q = 0.0, gain_dq = 0.0, gain_ddq = 0.0;
  /// The designs used.
  Sos butterworth;
  std::vector<double> differentiator;
};

/// The differentiator length used for sampling rate fs and band edges pass < stop (Hz).
int differentiator_taps(const DerivativePipelineOptions& options, double fs, double pass,
                        double stop);

/// Runs the pipeline. Throws std::invalid_argument if the options are invalid or no segment is
/// long enough to filter.
DerivativeEstimate estimate_derivatives(const Recording& rec,
                                        const DerivativePipelineOptions& options = {});

/// Zero-phase FIR application: y[n] = sum_k h[k] x[n + (N-1)/2 - k] for the samples where the
/// support is inside x; others are 0 (callers drop them).
std::vector<double> apply_fir_zero_phase(const std::vector<double>& h,
                                         const std::vector<double>& x);

}  // namespace vnmpc
