#pragma once
// Parks-McClellan (Remez exchange) design of linear-phase FIR filters, including the
// differentiator type of MATLAB's firpm(..., 'differentiator') and scipy.signal.remez(...,
// type='differentiator').

#include <string>
#include <vector>

namespace vnmpc {

enum class RemezType { kBandpass, kDifferentiator };

struct RemezOptions {
  /// Grid points per extremal frequency (scipy's grid_density).
  int grid_density = 16;
  int max_iterations = 100;
};

struct RemezResult {
  std::vector<double> taps;
  /// Max weighted error on the design grid (the equiripple level |delta|).
  double max_weighted_error = 0.0;
  int iterations = 0;
  bool converged = false;
};

/// Designs `numtaps` taps. `bands` are edge pairs in Hz (0 <= ... <= fs/2, increasing),
/// `desired` one value per band (for kDifferentiator the response in that band is desired * f
/// with f in cycles per sample, so desired = 2 pi fs gives a derivative in 1/s), `weight` one
/// per band (empty: all 1; differentiator bands with nonzero desired are weighted by 1/f,
/// i.e. relative error, as in firpm and scipy). Throws std::invalid_argument on bad input.
///
/// Tap convention: y[n] = sum_k h[k] x[n + (N-1)/2 - k].
RemezResult remez(int numtaps, const std::vector<double>& bands, const std::vector<double>& desired,
                  const std::vector<double>& weight, RemezType type, double fs,
                  const RemezOptions& options = {});

/// The weighted error of `taps` on a dense grid of the bands (same weighting as remez()):
/// max over the grid of W(f) |D(f) - A(f)|, with A the (real) amplitude response.
double weighted_error(const std::vector<double>& taps, const std::vector<double>& bands,
                      const std::vector<double>& desired, const std::vector<double>& weight,
                      RemezType type, double fs, int points_per_band = 4000);

}  // namespace vnmpc
