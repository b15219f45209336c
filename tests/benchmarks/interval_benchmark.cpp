// ns per operation: vnmpc::Interval vs plain double vs Boost.Interval (rounded_transc_std with
// rounding-mode switches, the library's default rigorous policy).

#include <benchmark/benchmark.h>

#include <boost/numeric/interval.hpp>
#include <random>
#include <vector>

#include "model/interval.h"

namespace {

using BoostInterval =
    boost::numeric::interval<double,
                             boost::numeric::interval_lib::policies<
                                 boost::numeric::interval_lib::save_state<
                                     boost::numeric::interval_lib::rounded_transc_std<double>>,
                                 boost::numeric::interval_lib::checking_base<double>>>;

constexpr int kN = 1024;

template <class T>
std::vector<T> make_inputs(double lo, double hi) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<T> v;
  for (int i = 0; i < kN; ++i) {
    const double a = u(rng);
    if constexpr (std::is_same_v<T, double>) {
      v.push_back(a);
    } else {
      v.push_back(T(a, a + 1e-3 * std::abs(a)));
    }
  }
  return v;
}

template <class T, class Op>
void run(benchmark::State& state, Op op, double lo = 0.5, double hi = 2.0) {
  const auto x = make_inputs<T>(lo, hi);
  const auto y = make_inputs<T>(lo + 0.1, hi + 0.1);
  for (auto _ : state) {
    for (int i = 0; i < kN; ++i) {
      T r = op(x[i], y[i]);
      benchmark::DoNotOptimize(r);
    }
  }
  state.SetItemsProcessed(state.iterations() * kN);
  state.counters["ns_per_op"] =
      benchmark::Counter(static_cast<double>(state.iterations() * kN),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

#define VNMPC_BENCH_BINARY(NAME, EXPR)                                             \
  void NAME##_double(benchmark::State& s) {                                        \
    run<double>(s, [](auto a, [[maybe_unused]] auto b) { return EXPR; });          \
  }                                                                                \
  void NAME##_vnmpc(benchmark::State& s) {                                         \
    run<vnmpc::Interval>(s, [](auto a, [[maybe_unused]] auto b) { return EXPR; }); \
  }                                                                                \
  void NAME##_boost(benchmark::State& s) {                                         \
    run<BoostInterval>(s, [](auto a, [[maybe_unused]] auto b) { return EXPR; });   \
  }                                                                                \
  BENCHMARK(NAME##_double);                                                        \
  BENCHMARK(NAME##_vnmpc);                                                         \
  BENCHMARK(NAME##_boost)

VNMPC_BENCH_BINARY(add, a + b);
VNMPC_BENCH_BINARY(mul, a* b);
VNMPC_BENCH_BINARY(div, a / b);

using boost::numeric::exp;
using boost::numeric::sin;
using boost::numeric::sqrt;
using std::exp;
using std::sin;
using std::sqrt;
VNMPC_BENCH_BINARY(sqrt, sqrt(a));
VNMPC_BENCH_BINARY(exp, exp(a));
VNMPC_BENCH_BINARY(sin, sin(a));

}  // namespace

BENCHMARK_MAIN();
