// Filter and differentiate 10^6 samples (both joints): the derivative pipeline's throughput.

#include <benchmark/benchmark.h>

#include <cmath>

#include "filters/derivative_pipeline.h"

namespace {

vnmpc::Recording make_recording(int n, double fs) {
  vnmpc::Recording rec;
  rec.source = "benchmark";
  const double step = 2 * M_PI / 8192;
  for (int i = 0; i < n; ++i) {
    const double t = i / fs;
    rec.t.push_back(t);
    rec.y1.push_back(std::floor(std::sin(0.7 * t) / step) * step);
    rec.y3.push_back(std::floor(0.5 * std::cos(2.1 * t) / step) * step);
    rec.input.push_back(0.1 * std::sin(t));
    rec.lines.push_back(i + 2);
  }
  return rec;
}

void BM_DerivativePipeline(benchmark::State& state) {
  const vnmpc::Recording rec = make_recording(static_cast<int>(state.range(0)), 1000.0);
  for (auto _ : state) {
    vnmpc::DerivativeEstimate e = vnmpc::estimate_derivatives(rec);
    benchmark::DoNotOptimize(e);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_DerivativePipeline)->Arg(1000000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
