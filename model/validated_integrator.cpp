#include "model/validated_integrator.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "model/internal/affine_taylor.h"
#include "model/internal/taylor_evaluator.h"

namespace vnmpc {

using internal::AffineTaylorEvaluator;
using internal::TaylorEvaluator;

std::string ValidatedIntegratorOptions::validate() const {
  if (order < 2 || order > 40) return "expected order in 2..40, got " + std::to_string(order);
  if (thin_order < 2 || thin_order > 40)
    return "expected thin_order in 2..40, got " + std::to_string(thin_order);
  if (apriori_order < 1) return "expected apriori_order >= 1";
  if (min_order < 0 || min_order == 1 || min_order > 40)
    return "expected min_order 0 (off) or in 2..40, got " + std::to_string(min_order);
  if (!(affine_max_error_share > 0.0)) return "expected affine_max_error_share > 0";
  if (!(affine_box_reset >= 1.0)) return "expected affine_box_reset >= 1";
  if (!(variation_interval >= 0.0) || !std::isfinite(variation_interval))
    return "expected variation_interval >= 0";
  if (jacobian_order < 1) return "expected jacobian_order >= 1";
  if (jacobian_pieces < 1 || jacobian_pieces > 64) return "expected jacobian_pieces in 1..64";
  if (!(abs_tol > 0.0)) return "expected abs_tol > 0";
  if (!(rel_tol >= 0.0)) return "expected rel_tol >= 0";
  if (!(min_step > 0.0) || !(max_step >= min_step)) return "expected 0 < min_step <= max_step";
  if (max_steps < 1) return "expected max_steps >= 1";
  if (max_input_symbols < 1) return "expected max_input_symbols >= 1";
  if (remainder_symbol_steps < 0 || remainder_symbol_steps > 64)
    return "expected remainder_symbol_steps in 0..64";
  if (!(blow_up_width > 0.0)) return "expected blow_up_width > 0";
  return {};
}

std::string to_string(IntegrationStatus status) {
  switch (status) {
    case IntegrationStatus::kCompleted:
      return "completed";
    case IntegrationStatus::kStepSizeUnderflow:
      return "step-size-underflow";
    case IntegrationStatus::kBlowUp:
      return "blow-up";
    case IntegrationStatus::kMaxSteps:
      return "max-steps";
    case IntegrationStatus::kLeftRegion:
      return "left-region";
    case IntegrationStatus::kDeadline:
      return "deadline";
  }
  return "?";
}

std::string ValidatedIntegratorSummary::brief_report() const {
  std::ostringstream out;
  out << to_string(status) << " at t = " << t_reached << " s after " << steps << " steps ("
      << rejected_steps << " rejected), " << seconds * 1e3 << " ms";
  if (!message.empty()) out << ": " << message;
  return out.str();
}

std::vector<Interval> Tube::at(double t) const {
  std::vector<Interval> result;
  for (const auto& s : steps) {
    if (t < s.t_lo || t > s.t_hi) continue;
    if (result.empty()) {
      result = s.all;
    } else {
      for (std::size_t i = 0; i < result.size(); ++i) result[i] = hull(result[i], s.all[i]);
    }
  }
  return result;
}

struct ValidatedIntegrator::Workspace {
  Workspace(const OdeModel& model, int order, int max_grad, int max_symbols)
      : center(model.graph(), order, 0),
        jac(model.graph(), order, max_grad),
        rem(model.graph(), order + 1, 0),
        affine(model.graph(), order, max_symbols) {}
  TaylorEvaluator center, jac, rem;
  AffineTaylorEvaluator affine;
  std::vector<AffineTaylorEvaluator::Input> ay, au, ap;  // the affine pass's inputs
  std::vector<AffineTaylorEvaluator::Input> flow;        // the Taylor polynomial at h, per state
  std::vector<Interval> r_in;
  std::vector<Interval> graph_values, jd;
  std::vector<Interval> coef_hull, grad_hull,
      coef_mv;  // states x (K+1) [x G]: the set's coefficients
  TaylorEvaluator::Seeds seeds;
  std::vector<internal::SymbolPair> pairs;  // the product symbols of the affine pass
};

namespace {

// 1e-09, 0.016: a step or time for messages.
std::string short_number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

double mag_or_zero(const Interval& x) { return x.is_empty() ? 0.0 : x.mag(); }

Interval symmetric(double r) { return Interval::unchecked(-r, r); }

}  // namespace

ValidatedIntegrator::ValidatedIntegrator(const OdeModel& model, ValidatedIntegratorOptions options)
    : model_(model), options_(options) {
  if (const std::string why = options_.validate(); !why.empty()) {
    throw std::invalid_argument("ValidatedIntegratorOptions: " + why);
  }
  const int max_grad = model.n_states() + model.n_params() + model.n_inputs();
  const int np = model.n_params();
  const int input_symbols = (options_.max_input_symbols + 1) * model.n_inputs();
  const int products = options_.product_symbols
                           ? np * (np - 1) / 2 + np * input_symbols +
                                 np * (options_.remainder_symbol_steps + 1) * model.n_states()
                           : 0;
  const int max_symbols =
      np + input_symbols + products + (options_.remainder_symbol_steps + 1) * model.n_states();
  ws_ = std::make_unique<Workspace>(model, std::max(options_.order, options_.thin_order), max_grad,
                                    max_symbols);
  // States that f depends on (cutting the others cannot tighten anything).
  used_state_.assign(model.n_states(), false);
  const auto& nodes = model.graph().nodes();
  for (const auto& node : nodes) {
    for (int operand : {node.a, node.b}) {
      if (operand >= 0 && nodes[operand].op == ExprOp::kState)
        used_state_[nodes[operand].index] = true;
    }
  }
  // Degree of each node in the inputs: 0 none, 1 affine, 2 anything else.
  std::vector<int> degree(nodes.size(), 0);
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const ExprNode& node = nodes[i];
    const int da = node.a >= 0 ? degree[node.a] : 0;
    const int db = node.b >= 0 ? degree[node.b] : 0;
    switch (node.op) {
      case ExprOp::kInput:
        degree[i] = 1;
        break;
      case ExprOp::kAdd:
      case ExprOp::kSub:
        degree[i] = std::max(da, db);
        break;
      case ExprOp::kNeg:
        degree[i] = da;
        break;
      case ExprOp::kMul:
        degree[i] = std::min(2, da + db);
        break;
      case ExprOp::kDiv:
        degree[i] = db > 0 ? 2 : da;
        break;
      case ExprOp::kSqr:
        degree[i] = std::min(2, 2 * da);
        break;
      case ExprOp::kSin:
      case ExprOp::kCos:
        degree[i] = da > 0 ? 2 : 0;
        break;  // b is the partner, not an operand
      default:
        degree[i] = 0;
        break;
    }
  }
  affine_in_inputs_ = true;
  for (int out : model.graph().outputs()) affine_in_inputs_ &= out >= 0 && degree[out] <= 1;
}

ValidatedIntegrator::~ValidatedIntegrator() = default;

SetState ValidatedIntegrator::initial(const std::vector<Interval>& y0,
                                      const std::vector<Interval>& params, double t0,
                                      bool state_symbols) const {
  const int n = model_.n_states();
  if (static_cast<int>(y0.size()) != n || static_cast<int>(params.size()) != model_.n_params()) {
    throw std::invalid_argument(
        "expected " + std::to_string(n) + " states and " + std::to_string(model_.n_params()) +
        " parameters, got " + std::to_string(y0.size()) + " and " + std::to_string(params.size()));
  }
  SetState s;
  s.t = t0;
  s.center.resize(n);
  s.r.resize(n);
  s.box = y0;
  for (int i = 0; i < n; ++i) {
    if (y0[i].is_empty() || !y0[i].is_bounded())
      throw std::invalid_argument("expected a bounded initial box");
    s.center[i] = y0[i].mid();
    s.r[i] = y0[i] - s.center[i];
  }
  s.b.assign(static_cast<std::size_t>(n) * n, 0.0);
  s.b_inv.assign(static_cast<std::size_t>(n) * n, Interval(0.0));
  for (int i = 0; i < n; ++i) {
    s.b[i * n + i] = 1.0;
    s.b_inv[i * n + i] = Interval(1.0);
  }
  for (int j = 0; j < model_.n_params(); ++j) {
    if (params[j].is_empty() || !params[j].is_bounded())
      throw std::invalid_argument("expected bounded parameters");
    if (params[j].is_point()) continue;
    s.symbols.push_back(params[j] - params[j].mid());
    s.symbol_param.push_back(j);
    s.symbol_id.push_back(s.next_symbol_id++);
    s.symbol_factors.push_back({-1, -1});
  }
  const std::size_t first_state_symbol = s.symbols.size();
  // Components thinner than jacobian_split_width (a decimal's rounding, not an uncertainty) stay
  // in the remainder, where the point-like steps' mean-value form keeps them tightest.
  const auto symbolised = [&](int i) {
    return state_symbols && !(y0[i].width() <= options_.jacobian_split_width);
  };
  if (state_symbols) {
    for (int i = 0; i < n; ++i) {
      if (!symbolised(i)) continue;
      s.symbols.push_back(s.r[i]);
      s.symbol_param.push_back(SetState::kInitialSymbol);
      s.symbol_id.push_back(s.next_symbol_id++);
      s.symbol_factors.push_back({-1, -1});
      s.r[i] = Interval(0.0);
    }
  }
  s.symbol_state.assign(s.symbols.size(), -1);
  s.a.assign(static_cast<std::size_t>(n) * s.symbols.size(), 0.0);
  for (std::size_t c = first_state_symbol, i = 0; c < s.symbols.size(); ++i) {
    if (!symbolised(static_cast<int>(i))) continue;
    s.symbol_state[c] = static_cast<int>(i);
    s.a[i * s.symbols.size() + c] = 1.0;  // y_i = c_i + 1 * (y0_i - c_i)
    ++c;
  }
  return s;
}

ValidatedIntegratorSummary ValidatedIntegrator::integrate(
    const std::vector<Interval>& y0, const std::vector<Interval>& params,
    const std::vector<std::vector<Interval>>& inputs, double dt, double t_end, Tube* tube) {
  const auto start = std::chrono::steady_clock::now();
  if (!(dt > 0.0) || inputs.empty()) throw std::invalid_argument("expected dt > 0 and inputs");
  SetState state = initial(y0, params, 0.0);
  ValidatedIntegratorSummary total;
  for (std::size_t j = 0; state.t < t_end; ++j) {
    const double next = std::min(t_end, static_cast<double>(j + 1) * dt);
    const auto& u = inputs[std::min(j, inputs.size() - 1)];
    ValidatedIntegratorSummary s = advance(state, params, u, next, tube);
    total.steps += s.steps;
    total.rejected_steps += s.rejected_steps;
    total.mean_value_steps += s.mean_value_steps;
    total.t_reached = s.t_reached;
    if (!s.ok()) {
      total.status = s.status;
      total.message = s.message;
      break;
    }
  }
  total.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return total;
}

ValidatedIntegratorSummary ValidatedIntegrator::advance(SetState& st,
                                                        const std::vector<Interval>& params,
                                                        const std::vector<Interval>& input,
                                                        double t_end, Tube* tube,
                                                        const std::vector<Interval>* keep_inside,
                                                        const std::vector<double>* variation) {
  const auto start = std::chrono::steady_clock::now();
  const int n = model_.n_states();
  const int m = model_.n_inputs();
  const int np = model_.n_params();
  if (static_cast<int>(params.size()) != np || static_cast<int>(input.size()) != m) {
    throw std::invalid_argument("expected " + std::to_string(np) + " parameters and " +
                                std::to_string(m) + " inputs");
  }
  if (keep_inside && static_cast<int>(keep_inside->size()) != n) {
    throw std::invalid_argument("expected a region of " + std::to_string(n) + " components, got " +
                                std::to_string(keep_inside->size()));
  }
  bool varying = false;
  if (variation) {
    if (static_cast<int>(variation->size()) != m)
      throw std::invalid_argument("expected " + std::to_string(m) + " input variations");
    for (double v : *variation) {
      if (!(v >= 0.0) || !std::isfinite(v))
        throw std::invalid_argument("expected finite input variations >= 0");
      varying |= v > 0.0;
    }
    if (varying && keep_inside)
      throw std::invalid_argument("a region check needs held inputs (no variation)");
  }
  const double piece = options_.variation_interval;
  const int count = varying && piece > 0.0 && t_end > st.t
                        ? static_cast<int>(std::min(1e6, std::ceil((t_end - st.t) / piece - 1e-9)))
                        : 1;
  if (count >= 2) {
    // Pieces of equal length, at most `piece` each (to rounding); the last ends at t_end.
    const double t0 = st.t;
    ValidatedIntegratorSummary total;
    for (int k = 1; k <= count; ++k) {
      const double tk = k == count ? t_end : t0 + (t_end - t0) * k / count;
      ValidatedIntegratorSummary s = advance(st, params, input, tk, tube, nullptr, variation);
      // (Each piece is at most `piece` long up to rounding, so it does not split again.)
      s.steps += total.steps;
      s.rejected_steps += total.rejected_steps;
      s.mean_value_steps += total.mean_value_steps;
      s.reduced_order_steps += total.reduced_order_steps;
      s.seconds += total.seconds;
      total = s;
      if (!total.ok()) break;
    }
    return total;
  }
  ValidatedIntegratorSummary summary;
  summary.t_reached = st.t;
  // Varying inputs (see the header): the steps of this call are those of the mean input; their
  // hull gives J and B, and the deviation bounds widen the steps and the end set at the end.
  const double t_start = st.t;
  const std::size_t first_step = tube ? tube->steps.size() : 0;
  std::vector<Interval> period_hull;
  SetState entry;
  if (varying) entry = st;
  auto apply_variation = [&](bool complete) {
    const double T = st.t - t_start;
    if (!varying || !(T > 0.0)) return true;
    const int nm = n + m;
    TaylorEvaluator::Seeds sd;
    sd.state.resize(n);
    std::iota(sd.state.begin(), sd.state.end(), 0);
    sd.input.resize(m);
    std::iota(sd.input.begin(), sd.input.end(), n);
    sd.param.assign(np, -1);
    std::vector<Interval> region(period_hull);
    std::vector<double> widen(n, 0.0), e1(n), e2(n);
    const Interval Ti(T);
    for (int attempt = 0; attempt < 6; ++attempt) {
      for (int i = 0; i < n; ++i) region[i] = period_hull[i] + symmetric(widen[i]);
      ws_->jac.run(region.data(), input.data(), params.data(), 2, nm, &sd, 2);
      // |Psi(t, s)| <= exp(M (t - s)) <= exp(M T) entrywise for t - s in [0, T], M the
      // nonnegative majorant of J (M_ii = max(0, sup J_ii): a damped component costs nothing;
      // M_iq = sup |J_iq|), by comparison for |e_i|; nonnegative, so monotone in t - s. The
      // series of exp(M T) up to order 24, every term rounded up, plus its tail.
      std::vector<Interval> aT(static_cast<std::size_t>(n) * n);
      Interval row_max(0.0);
      for (int i = 0; i < n; ++i) {
        Interval row(0.0);
        for (int q = 0; q < n; ++q) {
          const Interval jiq = ws_->jac.grad(i, 1)[q];
          if (!jiq.is_bounded() || jiq.is_empty()) return false;
          aT[i * n + q] = Interval(q == i ? std::max(0.0, jiq.hi()) : jiq.mag()) * Ti;
          row += Interval(aT[i * n + q].mag());
        }
        row_max = Interval(std::max(row_max.hi(), row.hi()));
      }
      constexpr int kTerms = 24;
      if (!(row_max.hi() < 8.0)) return false;  // the interval is long for these dynamics
      std::vector<Interval> term(static_cast<std::size_t>(n) * n, Interval(0.0)), next_term(term),
          phi(term);
      for (int i = 0; i < n; ++i) term[i * n + i] = Interval(1.0);
      Interval factorial(1.0), rho_pow(1.0);
      for (int k = 0; k <= kTerms; ++k) {
        for (std::size_t e = 0; e < phi.size(); ++e) phi[e] += term[e];
        for (int i = 0; i < n; ++i) {
          for (int q = 0; q < n; ++q) {
            Interval acc(0.0);
            for (int l = 0; l < n; ++l) acc += term[i * n + l] * aT[l * n + q];
            next_term[i * n + q] = acc / Interval(static_cast<double>(k + 1));
          }
        }
        term.swap(next_term);
        rho_pow *= row_max;
        factorial *= Interval(static_cast<double>(k + 1));
      }
      // Tail: sum over k > kTerms of rho^k / k! <= rho^(K+1) / (K+1)! / (1 - rho / (K+2)).
      const Interval tail = rho_pow / factorial /
                            (Interval(1.0) - row_max / Interval(static_cast<double>(kTerms + 2)));
      for (auto& x : phi) x = Interval(x.hi()) + Interval(tail.hi());
      // beta = |B| variation, c = |2 G2 - 2 J B| variation (B' f - J1 B, J and J1 both in [J]).
      std::vector<Interval> beta(n, Interval(0.0)), cvec(n, Interval(0.0));
      for (int i = 0; i < n; ++i) {
        for (int l = 0; l < m; ++l) {
          const double v = (*variation)[l];
          if (v == 0.0) continue;
          const Interval bil = ws_->jac.grad(i, 1)[n + l];
          Interval jb(0.0);
          for (int q = 0; q < n; ++q) jb += ws_->jac.grad(i, 1)[q] * ws_->jac.grad(q, 1)[n + l];
          const Interval c = Interval(2.0) * ws_->jac.grad(i, 2)[n + l] - Interval(2.0) * jb;
          if (!bil.is_bounded() || bil.is_empty() || !c.is_bounded() || c.is_empty()) return false;
          beta[i] += Interval(bil.mag()) * Interval(v);
          cvec[i] += Interval(c.mag()) * Interval(v);
        }
      }
      bool inside = true;
      for (int i = 0; i < n; ++i) {
        Interval a1(0.0), a2(0.0);
        for (int q = 0; q < n; ++q) {
          a1 += phi[i * n + q] * Interval(beta[q].hi());
          a2 += phi[i * n + q] * Interval(cvec[q].hi());
        }
        e1[i] = (Ti * a1).hi();
        e2[i] = (Interval(0.25) * Ti * Ti * a2).hi();
        if (!(e1[i] < widen[i] || e1[i] == 0.0)) inside = false;
      }
      if (inside) {
        // Every solution stays within e1 of the mean input's, inside `region`: the bounds hold.
        std::vector<double> e_end(e1);
        if (complete && affine_in_inputs_) {
          for (int i = 0; i < n; ++i) e_end[i] = std::min(e1[i], e2[i]);
        }
        for (int i = 0; i < n; ++i) {
          Interval add(0.0);
          for (int q = 0; q < n; ++q) add += st.b_inv[i * n + q] * symmetric(e_end[q]);
          st.r[i] += add;
          st.box[i] += symmetric(e_end[i]);
        }
        if (tube) {
          for (std::size_t k = first_step; k < tube->steps.size(); ++k) {
            TubeStep& step = tube->steps[k];
            const bool last = k + 1 == tube->steps.size();
            for (int i = 0; i < n; ++i) {
              step.all[static_cast<std::size_t>(i)] += symmetric(e1[i]);
              step.end[static_cast<std::size_t>(i)] += symmetric(last ? e_end[i] : e1[i]);
            }
          }
        }
        return true;
      }
      for (int i = 0; i < n; ++i) widen[i] = std::max(2.0 * e1[i], 1.0625 * widen[i]);
    }
    return false;
  };
  auto finish = [&](IntegrationStatus status, std::string message) {
    if (varying && st.t > t_start && !apply_variation(status == IntegrationStatus::kCompleted)) {
      // No bound on the input's variation: nothing of this call is proved.
      st = entry;
      if (tube) tube->steps.resize(first_step);
      status = IntegrationStatus::kStepSizeUnderflow;
      message = "the effect of the input's variation could not be bounded";
    }
    summary.status = status;
    summary.message = std::move(message);
    summary.t_reached = st.t;
    summary.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return summary;
  };

  // Centres of parameters and inputs, and this control step's input symbols.
  std::vector<Interval> p_hat(np), u_hat(m);
  for (int j = 0; j < np; ++j) p_hat[j] = Interval(params[j].mid());
  for (int l = 0; l < m; ++l) {
    if (input[l].is_empty() || !input[l].is_bounded())
      throw std::invalid_argument("expected bounded inputs");
    u_hat[l] = Interval(input[l].mid());
  }
  // Folds symbol c into the remainder box: r += B^-1 (a_c sigma_c), then drops it (in place:
  // no allocation once st.a has its capacity).
  auto fold_symbol = [&](int c) {
    const int s_count = static_cast<int>(st.symbols.size());
    for (int i = 0; i < n; ++i) {
      Interval add(0.0);
      for (int q = 0; q < n; ++q)
        add += st.b_inv[i * n + q] * (st.symbols[c] * st.a[q * s_count + c]);
      st.r[i] += add;
    }
    for (int i = 0, to = 0; i < n; ++i) {
      for (int k = 0; k < s_count; ++k) {
        if (k != c) st.a[to++] = st.a[i * s_count + k];
      }
    }
    st.a.resize(static_cast<std::size_t>(n) * (s_count - 1));
    st.symbols.erase(st.symbols.begin() + c);
    st.symbol_param.erase(st.symbol_param.begin() + c);
    st.symbol_id.erase(st.symbol_id.begin() + c);
    st.symbol_factors.erase(st.symbol_factors.begin() + c);
    if (c < static_cast<int>(st.symbol_state.size()))
      st.symbol_state.erase(st.symbol_state.begin() + c);
  };
  // Appends a symbol with zero sensitivities (the state does not depend on it yet).
  auto push_symbol = [&](const Interval& value, int code, std::array<int, 2> factors) {
    const int s_count = static_cast<int>(st.symbols.size());
    const int s2 = s_count + 1;
    st.a.resize(static_cast<std::size_t>(n) * s2);
    for (int i = n - 1; i >= 0; --i) {  // widen the rows in place, from the back
      for (int c = s_count - 1; c >= 0; --c) st.a[i * s2 + c] = st.a[i * s_count + c];
      st.a[i * s2 + s_count] = 0.0;
    }
    st.symbols.push_back(value);
    st.symbol_param.push_back(code);
    st.symbol_id.push_back(st.next_symbol_id++);
    st.symbol_factors.push_back(factors);
    st.symbol_state.resize(st.symbols.size() - 1, -1);
    st.symbol_state.push_back(-1);
    return s_count;
  };
  // Folds the product symbols that have the symbol named `id` as a factor.
  auto fold_products_of = [&](int id) {
    for (int c = static_cast<int>(st.symbols.size()) - 1; c >= 0; --c) {
      if (st.symbol_factors[c][0] == id || st.symbol_factors[c][1] == id) fold_symbol(c);
    }
  };
  // The symbol of a kind to fold next (Options::fold_smallest): the one whose share of the set's
  // width, sum_i |a_ic| |sigma_c| / rad(box_i), is least; else the oldest.
  auto next_to_fold = [&](auto&& kind) {
    const int s_count = static_cast<int>(st.symbols.size());
    int best = -1;
    double least = 0.0;
    for (int c = 0; c < s_count; ++c) {
      if (!kind(st.symbol_param[c])) continue;
      if (!options_.fold_smallest) return c;
      double share = 0.0;
      const double mag = st.symbols[c].mag();
      for (int i = 0; i < n; ++i) {
        const double rad = st.box[i].rad();
        share += std::fabs(st.a[i * s_count + c]) * mag / (rad > 0.0 ? rad : 1e-300);
      }
      if (best < 0 || share < least) best = c, least = share;
    }
    return best;
  };
  constexpr int kRemainder = SetState::kRemainderSymbol;
  auto is_input = [m](int code) { return code < 0 && code >= -m; };
  auto is_remainder = [](int code) { return code == kRemainder; };
  std::vector<int> input_symbol(m, -1);
  for (int l = 0; l < m; ++l) {
    if (input[l].is_point()) continue;
    // Fold an input symbol into the remainder box when there are too many.
    if (st.input_symbols >= options_.max_input_symbols) {
      const int c = next_to_fold(is_input);
      if (c >= 0) {
        const int id = st.symbol_id[c];
        fold_symbol(c);
        fold_products_of(id);
        --st.input_symbols;
      }
    }
    input_symbol[l] = push_symbol(input[l] - input[l].mid(), -1 - l, {-1, -1});
    ++st.input_symbols;
  }
  int S = static_cast<int>(st.symbols.size());

  // Gradient directions: states, uncertain parameters, this step's uncertain inputs.
  auto& seeds = ws_->seeds;
  seeds.state.resize(n);
  seeds.param.assign(np, -1);
  seeds.input.assign(m, -1);
  std::iota(seeds.state.begin(), seeds.state.end(), 0);
  int G = n;
  for (int code : st.symbol_param) {
    if (code >= 0) seeds.param[code] = G++;
  }
  for (int l = 0; l < m; ++l) {
    if (input_symbol[l] >= 0) seeds.input[l] = G++;
  }
  // The gradient direction of each symbol, if current (parameters, this call's inputs); -1 for
  // older inputs and remainder symbols.
  std::vector<int> symbol_dim;
  auto map_symbol_dims = [&] {
    symbol_dim.assign(S, -1);
    for (int c = 0; c < S; ++c) {
      if (st.symbol_param[c] >= 0) symbol_dim[c] = seeds.param[st.symbol_param[c]];
    }
    for (int l = 0; l < m; ++l) {
      if (input_symbol[l] >= 0) symbol_dim[input_symbol[l]] = seeds.input[l];
    }
  };
  map_symbol_dims();

  std::vector<Interval> yc(n), boxh(n), ytilde(n), next(n), z(n), phi(n), e(n);
  std::vector<Interval> jy(static_cast<std::size_t>(n) * n), mr(static_cast<std::size_t>(n) * n),
      cmat(static_cast<std::size_t>(n) * n), qinv(static_cast<std::size_t>(n) * n), rnew(n), rep(n),
      dir(n);
  std::vector<double> anew(static_cast<std::size_t>(n) * S), tol(n);

  // Remainder symbols (Options::remainder_symbol_steps), before a wide step: B r = B m +
  // B (r - m) exactly, the second part as n symbols of their own and r the point m = mid(r).
  // Those older than remainder_symbol_steps steps are folded back into r first.
  const std::size_t max_symbols = static_cast<std::size_t>(ws_->affine.max_symbols());
  st.a.reserve(static_cast<std::size_t>(n) * max_symbols);
  st.symbols.reserve(max_symbols);
  st.symbol_param.reserve(max_symbols);
  anew.reserve(static_cast<std::size_t>(n) * max_symbols);
  symbol_dim.reserve(max_symbols);
  auto symbolise_remainder = [&] {
    int count = 0;
    for (int code : st.symbol_param) count += is_remainder(code);
    while (count > 0 && count + n > options_.remainder_symbol_steps * n) {
      const int c = next_to_fold(is_remainder);
      const int id = st.symbol_id[c];
      fold_symbol(c);
      fold_products_of(id);
      --count;
    }
    for (int l = 0; l < n; ++l) {
      if (st.r[l].is_point()) continue;
      const Interval centre(st.r[l].mid());
      const int c = push_symbol(st.r[l] - centre, kRemainder, {-1, -1});
      const int s2 = c + 1;
      for (int i = 0; i < n; ++i) st.a[i * s2 + c] = st.b[i * n + l];
      st.r[l] = centre;
    }
    // Indices moved: this call's input symbols are the last of their input.
    S = static_cast<int>(st.symbols.size());
    for (int c = 0; c < S; ++c) {
      const int code = st.symbol_param[c];
      if (is_input(code) && input_symbol[-1 - code] >= 0) input_symbol[-1 - code] = c;
    }
    map_symbol_dims();
    anew.resize(static_cast<std::size_t>(n) * S);
  };
  // Product symbols (Options::product_symbols): one for each pair of uncertain parameters and
  // each uncertain parameter with each input and remainder symbol; then the pair list for the
  // affine pass.
  auto& pairs = ws_->pairs;
  pairs.reserve(max_symbols);
  auto ensure_products = [&] {
    // Symbols are appended with increasing names and folded in place, so st.symbol_id is
    // sorted; symbols named from st.products_upto on are those new since the last call.
    auto find = [&](int id) {
      const auto it = std::lower_bound(st.symbol_id.begin(), st.symbol_id.end(), id);
      return it != st.symbol_id.end() && *it == id ? static_cast<int>(it - st.symbol_id.begin())
                                                   : -1;
    };
    const int s_count = static_cast<int>(st.symbols.size());
    for (int y = 0; y < s_count; ++y) {
      const int code = st.symbol_param[y];
      if (st.symbol_id[y] < st.products_upto || !(st.symbols[y].rad() > 0.0)) continue;
      if (!(code >= 0 || is_input(code) || is_remainder(code) || code == SetState::kInitialSymbol))
        continue;
      for (int x = 0; x < s_count; ++x) {
        if (st.symbol_param[x] < 0 || !(st.symbols[x].rad() > 0.0)) continue;
        if (code >= 0 && x >= y) continue;  // a parameter pair once
        push_symbol(Interval(-1.0, 1.0), SetState::kProductSymbol,
                    {st.symbol_id[x], st.symbol_id[y]});
      }
    }
    st.products_upto = st.next_symbol_id;
    pairs.clear();
    for (int c = 0; c < static_cast<int>(st.symbols.size()); ++c) {
      if (st.symbol_param[c] != SetState::kProductSymbol) continue;
      const int s = find(st.symbol_factors[c][0]), t = find(st.symbol_factors[c][1]);
      if (s >= 0 && t >= 0) pairs.push_back({s, t, c});
    }
    S = static_cast<int>(st.symbols.size());
    map_symbol_dims();
    anew.resize(static_cast<std::size_t>(n) * S);
  };
  Eigen::MatrixXd mid_mr(n, n), sorted(n, n), q(n, n);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(n, n);
  std::vector<int> perm(n), order(n), cut;  // QR column order; states cut for the Jacobian
  std::vector<Interval> sub(n);
  std::vector<double> weight(n), center_new(n), scale(n);

  const double thin = options_.jacobian_split_width;
  bool thin_inputs = true;
  for (int j = 0; j < np; ++j) thin_inputs &= params[j].width() <= thin * params[j].mag();
  for (int l = 0; l < m; ++l) thin_inputs &= input[l].width() <= thin;
  auto thin_step = [&](const std::vector<Interval>& box) {
    if (!thin_inputs) return false;
    for (const auto& x : box) {
      if (!(x.width() <= thin)) return false;
    }
    return true;
  };
  double h_prev = options_.max_step;
  double rem_coef_width = 0.0, rem_tol = 1.0;  // the limiting remainder of the last step
  int rem_order = -1;                          // and its order
  bool full_order = false;  // this step was rejected at a reduced order: redo it at the full one
  while (st.t < t_end) {
    if (summary.steps >= options_.max_steps)
      return finish(IntegrationStatus::kMaxSteps, "max_steps reached");
    if (deadline_ && std::chrono::steady_clock::now() > *deadline_)
      return finish(IntegrationStatus::kDeadline, "the caller's deadline passed");
    const double remaining = t_end - st.t;
    for (int i = 0; i < n; ++i) {
      yc[i] = Interval(st.center[i]);
      boxh[i] = hull(st.box[i], yc[i]);
      tol[i] = std::max(options_.abs_tol, options_.rel_tol * st.box[i].width());
    }
    const bool thin_now = thin_step(boxh);
    if (options_.remainder_symbol_steps > 0 && !thin_now && !full_order) symbolise_remainder();
    pairs.clear();
    if (options_.product_symbols && !thin_now) ensure_products();
    // Point-like sets keep the mean-value form (rounding dominates there, and the interval
    // Jacobian of a point is tight); wider sets use the affine flow.
    bool affine = options_.affine && !thin_now;
    bool have_centre = false;
    const int K_full = thin_now ? options_.thin_order : options_.order;
    int K = K_full;
    if (!thin_now && !full_order && options_.min_order > 1 && options_.min_order < K) {
      // The least order whose step-size rule (choose_step, on the centre trajectory's
      // coefficients) allows the step the interval and max_step allow, at a sixteenth of the
      // tolerance: the remainder is taken over the a-priori box, wider than the centre, and up to
      // 4 tol of it is accepted. h_prev is left out of the cap: a lower order must not shorten
      // the steps that then lower it again. A step whose remainder is too wide at a reduced
      // order is redone at the full order rather than shortened (below).
      ws_->center.run(yc.data(), u_hat.data(), p_hat.data(), K);
      have_centre = true;
      const double cap = std::min(options_.max_step, remaining);
      constexpr double margin = 1.0 / 16.0;
      auto allows = [&](int k) {
        for (int i = 0; i < n; ++i) {
          for (int kk : {k, k - 1}) {
            const double c = mag_or_zero(ws_->center.coef(i, kk));
            if (c > 0.0 && 0.7 * std::pow(tol[i] * margin / c, 1.0 / kk) < cap) return false;
          }
        }
        return true;
      };
      for (int k = options_.min_order; k < K; ++k) {
        if (allows(k)) {
          K = k;
          break;
        }
      }
    }
    if (K != rem_order) rem_coef_width = 0.0;  // the last remainder predicts this order's only
    rem_order = K;
    // Step size from the decay of the centre trajectory's Taylor coefficients: from the point
    // pass (mean-value form, which needs it anyway) or from the affine forms' centres.
    double h = 0.0;
    auto choose_step = [&](auto&& magnitude) {
      h = std::min({options_.max_step, remaining, 1.25 * h_prev});
      for (int i = 0; i < n; ++i) {
        const double c1 = magnitude(i, K);
        const double c2 = magnitude(i, K - 1);
        if (c1 > 0.0) h = std::min(h, 0.7 * std::pow(tol[i] / c1, 1.0 / K));
        if (c2 > 0.0) h = std::min(h, 0.7 * std::pow(tol[i] / c2, 1.0 / (K - 1)));
      }
      // The remainder over the a-priori enclosure is what limits h: predict it from the last
      // step.
      if (rem_coef_width > 0.0)
        h = std::min(h, 0.9 * std::pow(rem_tol / rem_coef_width, 1.0 / (K + 1)));
      h = std::max(h, std::min(options_.min_step, remaining));
    };
    auto centre_pass = [&] {
      if (have_centre) return;
      ws_->center.run(yc.data(), u_hat.data(), p_hat.data(), K);
      have_centre = true;
    };
    auto centre_magnitude = [&](int i, int k) { return mag_or_zero(ws_->center.coef(i, k)); };
    if (!affine) {
      centre_pass();
      choose_step(centre_magnitude);
    }
    // Taylor coefficients over the whole set (independent of h): affine forms, or intervals with
    // gradients for the mean-value form (below).
    const int KJ = std::min(options_.jacobian_order, K);
    auto& ch = ws_->coef_hull;
    auto& gh = ws_->grad_hull;
    ch.assign(static_cast<std::size_t>(n) * (K + 1), Interval::empty());
    gh.assign(static_cast<std::size_t>(n) * (KJ + 1) * G, Interval::empty());
    // Affine symbols: the S symbols, then the n remainder components (none while r is a point,
    // as after symbolise_remainder(): their columns would be zero).
    const bool r_point =
        std::all_of(st.r.begin(), st.r.end(), [](const Interval& x) { return x.is_point(); });
    const int NA = r_point ? S : S + n;
    if (affine) {
      // The set as affine forms over normalised symbols: symbol c is sigma_c = m_c + rho_c e_c,
      // remainder component l is r_l = m_l + rho_l e_{S+l}; y = yhat + A sigma + B r.
      auto& ay = ws_->ay;
      auto& au = ws_->au;
      auto& ap = ws_->ap;
      ay.resize(n);
      au.resize(m);
      ap.resize(np);
      for (int i = 0; i < n; ++i) {
        ay[i].l.assign(NA, 0.0);
        Interval centre(st.center[i]);
        double err = 0.0;
        for (int c = 0; c < S; ++c) {
          const Interval a(st.a[i * S + c]);
          centre += a * st.symbols[c].mid();
          const Interval coef = a * Interval(st.symbols[c].rad());
          ay[i].l[c] = coef.mid();
          err = internal::add_up(err, coef.rad());
        }
        for (int l = 0; l < n; ++l) {
          const Interval b(st.b[i * n + l]);
          centre += b * st.r[l].mid();
          const Interval coef = b * Interval(st.r[l].rad());
          if (!r_point) ay[i].l[S + l] = coef.mid();
          err = internal::add_up(err, coef.rad());
        }
        ay[i].c = centre.mid();
        ay[i].r = internal::add_up(err, centre.rad());
        // Where the representation is much wider than the box (the box was the tighter of the
        // last step's two enclosures), the component starts from its box: sound, and it keeps
        // the affine forms' nonlinear errors from growing with a width that is not there.
        double rad = ay[i].r;
        for (double v : ay[i].l) rad += std::fabs(v);
        if (rad > options_.affine_box_reset * boxh[i].rad()) {
          std::fill(ay[i].l.begin(), ay[i].l.end(), 0.0);
          ay[i].c = boxh[i].mid();
          ay[i].r = boxh[i].rad();
        }
      }
      auto constant = [&](AffineTaylorEvaluator::Input& in, const Interval& v) {
        in.l.assign(NA, 0.0);
        in.c = v.mid();
        in.r = v.rad();
      };
      auto symbol = [&](AffineTaylorEvaluator::Input& in, const Interval& base, int c) {
        constant(in, base + st.symbols[c].mid());
        in.l[c] = st.symbols[c].rad();
      };
      for (int j = 0; j < np; ++j) constant(ap[j], p_hat[j]);
      for (int l = 0; l < m; ++l) constant(au[l], input[l].is_point() ? input[l] : u_hat[l]);
      for (int c = 0; c < S; ++c) {
        const int code = st.symbol_param[c];
        if (code >= 0) symbol(ap[code], p_hat[code], c);
      }
      for (int l = 0; l < m; ++l) {
        if (input_symbol[l] >= 0) symbol(au[l], u_hat[l], input_symbol[l]);
      }
      if (!ws_->affine.run(ay, au, ap, NA, K, pairs)) {
        // A denominator's affine range contains zero: this step uses the mean-value form.
        affine = false;
        ++summary.mean_value_steps;
      }
      for (int i = 0; i < n && affine; ++i) {
        for (int k = 0; k <= K; ++k) ch[i * (K + 1) + k] = ws_->affine.coef(i, k).range();
        const Interval tight = intersect(ch[i * (K + 1)], boxh[i]);
        if (!tight.is_empty()) ch[i * (K + 1)] = tight;
      }
    }
    // Coefficients and Jacobian over the set for the mean-value form: the hull over sub-boxes of
    // boxh (cut along the widest used states), intersected with what is known already.
    auto mean_value_coefficients = [&](bool intersect_known) {
      auto& cm = ws_->coef_mv;
      cm.assign(ch.size(), Interval::empty());
      cut.clear();
      std::iota(order.begin(), order.end(), 0);
      std::sort(order.begin(), order.end(),
                [&](int x, int y) { return boxh[x].width() > boxh[y].width(); });
      int pieces = 1;
      for (int i : order) {
        if (pieces * 2 > options_.jacobian_pieces || !used_state_[i] ||
            !(boxh[i].width() > options_.jacobian_split_width)) {
          continue;
        }
        cut.push_back(i);
        pieces *= 2;
      }
      for (int mask = 0; mask < pieces; ++mask) {
        sub = boxh;
        for (std::size_t c = 0; c < cut.size(); ++c) {
          const auto halves = boxh[cut[c]].bisect();
          sub[cut[c]] = (mask >> c) & 1 ? halves.second : halves.first;
        }
        ws_->jac.run(sub.data(), input.data(), params.data(), K, G, &seeds, KJ);
        for (int i = 0; i < n; ++i) {
          for (int k = 0; k <= K; ++k)
            cm[i * (K + 1) + k] = hull(cm[i * (K + 1) + k], ws_->jac.coef(i, k));
          for (int k = 0; k <= KJ; ++k) {
            for (int d = 0; d < G; ++d) {
              Interval& g = gh[(static_cast<std::size_t>(i) * (KJ + 1) + k) * G + d];
              g = hull(g, ws_->jac.grad(i, k)[d]);
            }
          }
        }
      }
      for (std::size_t x = 0; x < ch.size(); ++x) {
        const Interval both = intersect(ch[x], cm[x]);
        ch[x] = intersect_known && !both.is_empty() ? both : cm[x];
      }
    };
    if (affine) {
      auto affine_centre = [&](int i, int k) { return std::fabs(*ws_->affine.coef(i, k).c); };
      choose_step(affine_centre);
      // The tolerance is relative to the width the set will have: where the step itself makes
      // most of it (a point set under a wide input, as at the start of each NMPC prediction),
      // estimate it to first order, w + 2 h rad(y'), and choose again (h grows each round).
      for (int round = 0; round < 3; ++round) {
        bool grew = false;
        for (int i = 0; i < n; ++i) {
          const double ahead = options_.rel_tol *
                               (st.box[i].width() + 2.0 * h * ws_->affine.coef(i, 1).range().rad());
          if (ahead > 2.0 * tol[i]) {
            tol[i] = ahead;
            grew = true;
          }
        }
        if (!grew) break;
        choose_step(affine_centre);
      }
    } else {
      if (!(h > 0.0)) {  // the affine pass failed: no step chosen yet
        centre_pass();
        choose_step(centre_magnitude);
      }
      mean_value_coefficients(false);
    }
    auto set_coef = [&](int i, int k) -> const Interval& { return ch[i * (K + 1) + k]; };
    auto set_grad = [&](int i, int k, int d) -> const Interval& {
      return gh[(static_cast<std::size_t>(i) * (KJ + 1) + k) * G + d];
    };

    // A-priori enclosure and remainder; shrink h until both are acceptable.
    double t1 = 0.0;
    Interval hI, tau;
    bool accepted = false;
    while (true) {
      t1 = (h >= remaining) ? t_end : st.t + h;
      hI = Interval(t1) - Interval(st.t);
      tau = Interval::unchecked(0.0, hI.hi());
      // A-priori enclosure of order q (q = 1 is Picard-Lindelof). If
      //   S = sum_{k<q} [0,h]^k y^[k](box) + [0,h]^q y^[q](Y)  lies in the interior of Y,
      // every solution from the box stays in Y on [0, h]: were t_e < h the first exit time,
      // Taylor's theorem with Lagrange remainder puts y(t) in S for t <= t_e, so y(t_e) is in
      // the interior of Y and the solution stays in Y past t_e. Strict inclusion is required.
      const int q = std::min(options_.apriori_order, K + 1);
      auto taylor_part = [&](int i) {  // sum_{k<q} tau^k y^[k](box)
        Interval acc(0.0);
        for (int k = q - 1; k >= 0; --k) acc = acc * tau + set_coef(i, k);
        return acc;
      };
      const Interval tq = pow(tau, q);
      for (int i = 0; i < n; ++i) {
        Interval guess = set_coef(i, K);
        for (int k = K - 1; k >= 0; --k) guess = guess * tau + set_coef(i, k);
        ytilde[i] = guess;
      }
      bool valid = false;
      for (int iter = 0; iter < 8 && !valid; ++iter) {
        // Inflate each component by a fraction of its own spread over the step (never by
        // another component's scale), plus a floor for components that do not move yet.
        for (int i = 0; i < n; ++i) {
          const double spread = std::max(0.0, ytilde[i].width() - boxh[i].width());
          const double grow =
              0.25 * spread + 1e-12 * boxh[i].width() + 1e-15 * boxh[i].mag() + 1e-300;
          ytilde[i] += symmetric(grow);
        }
        ws_->rem.run(ytilde.data(), input.data(), params.data(), q);
        valid = true;
        for (int i = 0; i < n; ++i) {
          next[i] = taylor_part(i) + tq * ws_->rem.coef(i, q);
          const bool inside = next[i].is_bounded() && next[i].lo() > ytilde[i].lo() &&
                              next[i].hi() < ytilde[i].hi();
          if (!inside) valid = false;
        }
        for (int i = 0; i < n; ++i) ytilde[i] = valid ? next[i] : hull(ytilde[i], next[i]);
      }
      if (valid) {
        // Refine: the Taylor polynomial over the set for t in [0, h] plus the Lagrange remainder
        // over the validated enclosure is again an enclosure, and a tighter one; its remainder
        // is then re-evaluated over the tighter box.
        const Interval hk = pow(hI, K + 1);
        for (int pass = 0; pass < options_.refine_passes; ++pass) {
          ws_->rem.run(ytilde.data(), input.data(), params.data(), K + 1);
          for (int i = 0; i < n; ++i) {
            Interval acc = ws_->rem.coef(i, K + 1);
            for (int k = K; k >= 0; --k) acc = acc * tau + set_coef(i, k);
            const Interval refined = intersect(acc, ytilde[i]);
            if (!refined.is_empty()) ytilde[i] = refined;
          }
        }
        ws_->rem.run(ytilde.data(), input.data(), params.data(), K + 1);
        double worst = 0.0;  // largest remainder width relative to its tolerance
        rem_coef_width = 0.0;
        for (int i = 0; i < n; ++i) {
          z[i] = hk * ws_->rem.coef(i, K + 1);
          const double ratio = z[i].width() / tol[i];
          if (ratio > worst) {
            worst = ratio;
            rem_coef_width = ws_->rem.coef(i, K + 1).width();
            rem_tol = tol[i];
          }
        }
        if (worst <= 4.0 || h <= options_.min_step) {
          accepted = true;
          break;
        }
        ++summary.rejected_steps;
        if (K < K_full) break;  // redone at the full order
        // The remainder scales like h^(K+1): aim just below the tolerance.
        const double factor = std::clamp(0.9 * std::pow(1.0 / worst, 1.0 / (K + 1)), 0.1, 0.9);
        h = std::max(h * factor, options_.min_step);
        continue;
      }
      ++summary.rejected_steps;  // the a-priori enclosure (order q, whatever K) failed
      if (h <= options_.min_step) break;
      h = std::max(0.5 * h, options_.min_step);
    }
    if (!accepted && K < K_full && h > options_.min_step) {  // the remainder, at a reduced order
      full_order = true;
      continue;
    }
    full_order = false;
    if (!accepted) {
      return finish(IntegrationStatus::kStepSizeUnderflow,
                    "no a-priori enclosure could be validated with a step of " +
                        short_number(options_.min_step) + " s");
    }
    h_prev = h;

    // The remainder r enters the update below through r_in: the box r itself (mean-value
    // form), or [-1, 1]^n (affine form: the flow's remainder columns are in normalised symbols).
    auto& r_in = ws_->r_in;
    r_in.assign(n, Interval(-1.0, 1.0));
    bool use_affine = affine;
    if (use_affine) {
      double worst_fraction = 0.0;  // the largest share of the nonlinear error in a component
      // The flow y(t + h) = sum_k h^k y^[k] + z as an affine form over the symbols:
      // c + L e + M e_r + [-E, E]. With e_c = (sigma_c - m_c) / rho_c the symbol part becomes
      // A' sigma with A' = L / rho (rounded; the difference and the shift -A' m go to e).
      auto& flow = ws_->flow;
      flow.resize(n);
      for (int i = 0; i < n; ++i) {
        ws_->affine.polynomial(i, K, hI, flow[i]);
        const auto& f = flow[i];
        Interval ei = Interval(f.c) + symmetric(f.r) + z[i];
        double spread = f.r;  // for the direct enclosure: sum |L| + |M| + E
        for (int c = 0; c < S; ++c) {
          const double lc = f.l[c];
          spread = internal::add_up(spread, std::fabs(lc));
          const Interval& sym = st.symbols[c];
          const double rho = sym.rad();
          if (!(rho > 0.0)) {
            anew[i * S + c] = 0.0;
            ei += Interval(lc) * Interval(-1.0, 1.0);
            continue;
          }
          const double ac = lc / rho;
          anew[i * S + c] = ac;
          const Interval exact = Interval(lc) / Interval(rho);  // contains L / rho
          ei += (exact - ac) * (sym - sym.mid()) - Interval(ac) * sym.mid();
        }
        for (int l = 0; l < n; ++l) {
          const double ml = r_point ? 0.0 : f.l[S + l];
          spread = internal::add_up(spread, std::fabs(ml));
          mr[i * n + l] = Interval(ml);
          mid_mr(i, l) = ml;
        }
        e[i] = ei;
        dir[i] = Interval(f.c) + symmetric(spread) + z[i];
        if (spread > 0.0) worst_fraction = std::max(worst_fraction, f.r / spread);
      }
      // Where the set is so wide that the affine forms' nonlinear errors dominate, this step
      // uses the mean-value form (Jacobian over sub-boxes) instead.
      if (worst_fraction > options_.affine_max_error_share) {
        use_affine = false;
        centre_pass();
        mean_value_coefficients(true);
        ++summary.mean_value_steps;
      }
    }
    if (!use_affine) {
      for (int l = 0; l < n; ++l) r_in[l] = st.r[l];
      // Polynomial split at KJ: the low part in mean-value form (centre + Jacobian over the set),
      // the high part enclosed directly over the set.
      for (int i = 0; i < n; ++i) {
        Interval high(0.0);
        for (int k = K; k > KJ; --k) high = (high + set_coef(i, k)) * hI;
        for (int k = KJ; k > 0; --k) high = high * hI;
        Interval low = ws_->center.coef(i, KJ);
        for (int k = KJ - 1; k >= 0; --k) low = low * hI + ws_->center.coef(i, k);
        phi[i] = low + high;
      }
      std::vector<Interval>& jd = ws_->jd;
      jd.resize(static_cast<std::size_t>(n) * G);  // no allocation after the first step
      for (int i = 0; i < n; ++i) {
        for (int d = 0; d < G; ++d) {
          Interval acc = set_grad(i, KJ, d);
          for (int k = KJ - 1; k >= 0; --k) acc = acc * hI + set_grad(i, k, d);
          jd[i * G + d] = acc;
        }
        for (int l = 0; l < n; ++l) jy[i * n + l] = jd[i * G + l];
      }

      // Symbol sensitivities: Md = Jy A + direct terms; A' = mid(Md); E1 = (Md - A') D.
      for (int i = 0; i < n; ++i) {
        Interval e1(0.0);
        for (int c = 0; c < S; ++c) {
          Interval acc = symbol_dim[c] >= 0 ? jd[i * G + symbol_dim[c]] : Interval(0.0);
          for (int l = 0; l < n; ++l) acc += jy[i * n + l] * st.a[l * S + c];
          anew[i * S + c] = acc.mid();
          e1 += (acc - anew[i * S + c]) * st.symbols[c];
        }
        e[i] = phi[i] + e1 + z[i];
      }
      // Mr = Jy B
      for (int i = 0; i < n; ++i) {
        for (int l = 0; l < n; ++l) {
          Interval acc(0.0);
          for (int q = 0; q < n; ++q) acc += jy[i * n + q] * st.b[q * n + l];
          mr[i * n + l] = acc;
          mid_mr(i, l) = acc.mid();
        }
      }
    }
    // New basis B = D Q: Q from the QR of D^-1 mid(Mr), columns sorted by their size times the
    // width of r, with D = diag(2^k_i) the scale of what is wrapped in each component (its part
    // of Mr r plus e). Unscaled, an orthogonal basis mixes components of different scales (an
    // angle in rad and a speed in rad/s), and wrapping the error box e in it spreads the
    // speeds' error into the angles. Powers of two keep B = D Q and B^-1 = Q^-1 D^-1 exact.
    // Point-like steps keep D = I: there only rounding is wrapped, and the orthogonal basis is
    // the better conditioned one (B1p: w(y3, 4 s) 1e-11 with it, 4e-9 scaled).
    for (int i = 0; i < n; ++i) {
      double size = e[i].rad();
      for (int l = 0; l < n; ++l) size += std::fabs(mid_mr(i, l)) * r_in[l].rad();
      const bool usable = !thin_now && std::isfinite(size) && size > 1e-200;
      scale[i] = usable ? std::ldexp(1.0, std::ilogb(size)) : 1.0;
    }
    std::iota(perm.begin(), perm.end(), 0);
    for (int l = 0; l < n; ++l) {
      double norm2 = 0.0;
      for (int i = 0; i < n; ++i) {
        const double x = mid_mr(i, l) / scale[i];
        norm2 += x * x;
      }
      weight[l] = std::sqrt(norm2) * r_in[l].width();
    }
    std::stable_sort(perm.begin(), perm.end(), [&](int x, int y) { return weight[x] > weight[y]; });
    for (int l = 0; l < n; ++l) {
      for (int i = 0; i < n; ++i) sorted(i, l) = mid_mr(i, perm[l]) / scale[i];
    }
    qr.compute(sorted);
    q = qr.householderQ();
    if (!q.allFinite()) q.setIdentity();
    // Entries that D would scale into the subnormal range are dropped, so that D Q is exact.
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        if (std::fabs(q(i, j)) * scale[i] < 1e-290) q(i, j) = 0.0;
      }
    }
    // Enclosure of q^-1: with E = I - q^T q and ||E|| < 1, q^-1 = (I - E)^-1 q^T, so every
    // entry of q^-1 - q^T is bounded by ||E|| / (1 - ||E||) * max|q|.
    double enorm = 0.0, qmax = 0.0;
    for (int i = 0; i < n; ++i) {
      double row = 0.0;
      for (int j = 0; j < n; ++j) {
        Interval acc(i == j ? 1.0 : 0.0);
        for (int l = 0; l < n; ++l) acc -= Interval(q(l, i)) * q(l, j);
        row = internal::add_up(row, acc.mag());
        qmax = std::max(qmax, std::fabs(q(i, j)));
      }
      enorm = std::max(enorm, row);
    }
    if (!(enorm < 0.5)) {
      q.setIdentity();
      enorm = 0.0;
      qmax = 1.0;
    }
    const Interval slack_i = Interval(enorm) / (Interval(1.0) - Interval(enorm)) * Interval(qmax) *
                             static_cast<double>(n);
    const double slack = slack_i.hi();
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j)
        qinv[i * n + j] = (Interval(q(j, i)) + symmetric(slack)) * Interval(1.0 / scale[j]);
    }
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) q(i, j) *= scale[i];  // exact: a power of two, no underflow
    }
    // r' = (Q^-1 Mr) r + Q^-1 (e - yhat')
    for (int i = 0; i < n; ++i) center_new[i] = e[i].mid();
    for (int i = 0; i < n; ++i) {
      for (int l = 0; l < n; ++l) {
        Interval acc(0.0);
        for (int qq = 0; qq < n; ++qq) acc += qinv[i * n + qq] * mr[qq * n + l];
        cmat[i * n + l] = acc;
      }
    }
    for (int i = 0; i < n; ++i) {
      Interval acc(0.0);
      for (int l = 0; l < n; ++l) acc += cmat[i * n + l] * r_in[l];
      for (int l = 0; l < n; ++l) acc += qinv[i * n + l] * (e[l] - center_new[l]);
      rnew[i] = acc;
    }
    // The two enclosures of the new set: the representation and the direct mean-value form.
    bool bad = false;
    for (int i = 0; i < n; ++i) {
      Interval r_i(center_new[i]);
      for (int c = 0; c < S; ++c) r_i += st.symbols[c] * anew[i * S + c];
      for (int l = 0; l < n; ++l) r_i += rnew[l] * q(i, l);
      rep[i] = r_i;
      if (!use_affine) {
        Interval d_i = phi[i] + z[i];
        for (int l = 0; l < n; ++l) d_i += jy[i * n + l] * (boxh[l] - st.center[l]);
        for (int c = 0; c < S; ++c) {
          if (symbol_dim[c] >= 0) d_i += ws_->jd[i * G + symbol_dim[c]] * st.symbols[c];
        }
        dir[i] = d_i;
      }
      const Interval both = intersect(rep[i], dir[i]);
      if (both.is_empty() || !both.is_bounded() || both.width() > options_.blow_up_width)
        bad = true;
      next[i] = both;
    }
    if (bad) {
      return finish(IntegrationStatus::kBlowUp, "the enclosure became unbounded or too wide");
    }
    // Contract r with the box: every solution has y = yhat' + A' d + Q r with y in the box, so
    // its r lies in Q^-1 (box - yhat' - A' D). This keeps r from running away when the box
    // (the direct form) is the tighter enclosure.
    for (int i = 0; i < n; ++i) {
      Interval dev = next[i] - center_new[i];
      for (int c = 0; c < S; ++c) dev -= st.symbols[c] * anew[i * S + c];
      e[i] = dev;  // reuse as scratch
    }
    for (int i = 0; i < n; ++i) {
      Interval acc(0.0);
      for (int l = 0; l < n; ++l) acc += qinv[i * n + l] * e[l];
      const Interval both = intersect(rnew[i], acc);
      if (!both.is_empty()) rnew[i] = both;
    }

    // The box for all t in the step: Taylor polynomial in [0, h] over the set plus remainder.
    TubeStep step;
    if (tube || keep_inside || varying) {
      step.t_lo = st.t;
      step.t_hi = t1;
      step.all.resize(n);
      for (int i = 0; i < n; ++i) {
        Interval acc = ws_->rem.coef(i, K + 1);
        for (int k = K; k >= 0; --k) acc = acc * tau + set_coef(i, k);
        const Interval tight = intersect(acc, ytilde[i]);
        step.all[i] = hull(hull(tight.is_empty() ? ytilde[i] : tight, st.box[i]), next[i]);
      }
      step.end = next;
      if (varying) {
        if (period_hull.empty()) period_hull = step.all;
        for (int i = 0; i < n; ++i) period_hull[i] = hull(period_hull[i], step.all[i]);
      }
    }

    st.t = t1;
    st.center = center_new;
    st.a = anew;
    st.r = rnew;
    for (int i = 0; i < n; ++i) {
      for (int l = 0; l < n; ++l) {
        st.b[i * n + l] = q(i, l);
        st.b_inv[i * n + l] = qinv[i * n + l];
      }
    }
    st.box = next;
    ++summary.steps;
    if (K < K_full) ++summary.reduced_order_steps;
    bool left = false;
    if (keep_inside) {
      for (int i = 0; i < n; ++i) left |= !step.all[i].subset((*keep_inside)[i]);
    }
    if (tube) tube->steps.push_back(std::move(step));
    if (left) return finish(IntegrationStatus::kLeftRegion, "a step's box left the region");
  }
  return finish(IntegrationStatus::kCompleted, {});
}

}  // namespace vnmpc
