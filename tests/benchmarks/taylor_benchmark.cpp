// One Taylor pass of the pendulum's right-hand side (order 18): in interval arithmetic over a box,
// and in affine arithmetic over N symbols, the two costs that make up a validated step.

#include <benchmark/benchmark.h>

#include <vector>

#include "model/furuta_pendulum.h"
#include "model/internal/affine_taylor.h"
#include "model/internal/taylor_evaluator.h"
#include "model/parameter_set.h"

namespace {

constexpr int kOrder = 18;
const double kState[4] = {0.1, 0.5, 0.05, 1.0};

void BM_IntervalTaylorPass(benchmark::State& state) {
  vnmpc::FurutaPendulum model;
  vnmpc::internal::TaylorEvaluator ev(model.graph(), kOrder, 0);
  const auto params = vnmpc::paper_parameters().midpoint().values;
  std::vector<vnmpc::Interval> y(4), u{vnmpc::Interval(0.0, 0.2)};
  for (int i = 0; i < 4; ++i) y[i] = vnmpc::Interval(kState[i] - 0.01, kState[i] + 0.01);
  for (auto _ : state) {
    ev.run(y.data(), u.data(), params.data(), kOrder);
    benchmark::DoNotOptimize(ev.coef(0, kOrder));
  }
}
BENCHMARK(BM_IntervalTaylorPass);

void BM_AffineTaylorPass(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  vnmpc::FurutaPendulum model;
  vnmpc::internal::AffineTaylorEvaluator ev(model.graph(), kOrder, n);
  std::vector<vnmpc::internal::AffineTaylorEvaluator::Input> y(4), u(1), p(7);
  for (int i = 0; i < 4; ++i) {
    y[i].c = kState[i];
    y[i].l.assign(n, 1e-3);
  }
  u[0].c = 0.1;
  u[0].l.assign(n, 0.0);
  u[0].l[0] = 0.1;
  const auto params = vnmpc::paper_parameters().midpoint().values;
  for (int j = 0; j < 7; ++j) {
    p[j].c = params[j].mid();
    p[j].l.assign(n, 0.0);
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(ev.run(y, u, p, n, kOrder));
  }
}
BENCHMARK(BM_AffineTaylorPass)->Arg(1)->Arg(5)->Arg(14);

}  // namespace

BENCHMARK_MAIN();
