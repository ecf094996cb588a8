#pragma once
// Numeric Jacobians by central differences and a check that FAILS the running test (ADD_FAILURE)
// when an analytic Jacobian disagrees, with both matrices in the message (basalt test_utils semantics).
//
//   expect_jacobian_near([&](const Vec6& d) { return residual(SE3::exp(d) * T); }, Vec6::Zero(), J, 1e-6);
//
// Tolerance: max |J_analytic - J_numeric| <= tol * max(1, max |J_numeric|) (relative for large entries).

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <sstream>
#include <type_traits>

namespace esvo::test {

// Central-difference Jacobian of f: R^N -> R^M at x, step h.
template <class F, class Derived>
auto numeric_jacobian(F&& f, const Eigen::MatrixBase<Derived>& x, double h = 1e-6) {
  using XVec = Eigen::Matrix<double, Derived::RowsAtCompileTime, 1>;
  const XVec x0 = x;
  using YVec = typename std::decay_t<decltype(f(x0))>::PlainObject;
  const YVec y0 = f(x0);
  Eigen::Matrix<double, YVec::RowsAtCompileTime, Derived::RowsAtCompileTime> J(y0.rows(), x0.rows());
  for (Eigen::Index i = 0; i < x0.rows(); ++i) {
    XVec xp = x0;
    XVec xm = x0;
    xp(i) += h;
    xm(i) -= h;
    J.col(i) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

// Returns true if the Jacobians agree; otherwise records a non-fatal test failure and returns false.
template <class F, class Derived, class DerivedJ>
bool expect_jacobian_near(F&& f, const Eigen::MatrixBase<Derived>& x, const Eigen::MatrixBase<DerivedJ>& J_analytic,
                          double tol, double h = 1e-6) {
  const auto J_numeric = numeric_jacobian(f, x, h);
  if (J_numeric.rows() != J_analytic.rows() || J_numeric.cols() != J_analytic.cols()) {
    ADD_FAILURE() << "Jacobian size mismatch: analytic " << J_analytic.rows() << "x" << J_analytic.cols()
                  << ", numeric " << J_numeric.rows() << "x" << J_numeric.cols();
    return false;
  }
  const double scale = std::max(1.0, J_numeric.cwiseAbs().maxCoeff());
  const double err = (J_analytic - J_numeric).cwiseAbs().maxCoeff();
  if (!(err <= tol * scale)) {  // also fails on NaN
    std::ostringstream os;
    const Eigen::IOFormat fmt(8, 0, ", ", "\n", "  [", "]");
    os << "analytic Jacobian differs from the numeric one: max |diff| = " << err << " > " << tol * scale
       << "\nanalytic:\n"
       << J_analytic.format(fmt) << "\nnumeric:\n"
       << J_numeric.format(fmt) << "\nx = " << x.transpose();
    ADD_FAILURE() << os.str();
    return false;
  }
  return true;
}

}  // namespace esvo::test
