#pragma once
// Eigen integration for vnmpc::Interval: interval vectors and matrices (IVector, IMatrix).

#include <Eigen/Core>

#include "model/interval.h"

namespace Eigen {

template <>
struct NumTraits<vnmpc::Interval> : GenericNumTraits<double> {
  using Real = vnmpc::Interval;
  using NonInteger = vnmpc::Interval;
  using Nested = vnmpc::Interval;
  using Literal = vnmpc::Interval;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 2,
    AddCost = 4,
    MulCost = 12,
  };
  static inline Real epsilon() { return vnmpc::Interval(std::numeric_limits<double>::epsilon()); }
  static inline Real dummy_precision() { return vnmpc::Interval(1e-12); }
  static inline Real highest() { return vnmpc::Interval(std::numeric_limits<double>::max()); }
  static inline Real lowest() { return vnmpc::Interval(std::numeric_limits<double>::lowest()); }
  static inline int digits10() { return 15; }
};

template <typename BinaryOp>
struct ScalarBinaryOpTraits<vnmpc::Interval, double, BinaryOp> {
  using ReturnType = vnmpc::Interval;
};
template <typename BinaryOp>
struct ScalarBinaryOpTraits<double, vnmpc::Interval, BinaryOp> {
  using ReturnType = vnmpc::Interval;
};

}  // namespace Eigen

namespace vnmpc {

template <int Rows>
using IVectorN = Eigen::Matrix<Interval, Rows, 1>;
using IVector = Eigen::Matrix<Interval, Eigen::Dynamic, 1>;
using IMatrix = Eigen::Matrix<Interval, Eigen::Dynamic, Eigen::Dynamic>;

/// Componentwise hull.
template <class A, class B>
auto hull(const Eigen::MatrixBase<A>& x, const Eigen::MatrixBase<B>& y) {
  return x.binaryExpr(y, [](const Interval& a, const Interval& b) { return hull(a, b); }).eval();
}

/// Every component of x is a subset of the matching component of y.
template <class A, class B>
bool subset(const Eigen::MatrixBase<A>& x, const Eigen::MatrixBase<B>& y) {
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (!x(i).subset(y(i))) return false;
  }
  return true;
}

/// Midpoints and upper bounds of widths, componentwise.
template <class A>
Eigen::Matrix<double, A::RowsAtCompileTime, A::ColsAtCompileTime> mid(
    const Eigen::MatrixBase<A>& x) {
  return x.unaryExpr([](const Interval& a) { return a.mid(); });
}
template <class A>
Eigen::Matrix<double, A::RowsAtCompileTime, A::ColsAtCompileTime> width(
    const Eigen::MatrixBase<A>& x) {
  return x.unaryExpr([](const Interval& a) { return a.width(); });
}

}  // namespace vnmpc
