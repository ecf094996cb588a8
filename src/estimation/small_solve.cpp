#include "esvo/estimation/small_solve.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <utility>

namespace esvo::estimation {

// The pivoted LDLᵀ on a 3×3, step by step (a unit lower L and D in m's lower triangle and diagonal),
// then the two substitutions per column of the identity.
bool ldlt_inverse3(const Mat3& A, Mat3* inverse) noexcept {
  double m[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m[r][c] = A(r, c);
  }
  int perm[3];
  for (int k = 0; k < 3; ++k) {
    // Largest remaining diagonal entry (the first one on ties).
    int p = k;
    double biggest = std::abs(m[k][k]);
    for (int j = k + 1; j < 3; ++j) {
      if (std::abs(m[j][j]) > biggest) {
        biggest = std::abs(m[j][j]);
        p = j;
      }
    }
    perm[k] = p;
    if (p != k) {  // the symmetric swap of rows/columns k and p, on the lower triangle only
      for (int j = 0; j < k; ++j) std::swap(m[k][j], m[p][j]);
      for (int i = p + 1; i < 3; ++i) std::swap(m[i][k], m[i][p]);
      std::swap(m[k][k], m[p][p]);
      for (int i = k + 1; i < p; ++i) {
        const double tmp = m[i][k];
        m[i][k] = m[p][i];
        m[p][i] = tmp;
      }
    }
    if (k > 0) {
      double temp[2];
      for (int j = 0; j < k; ++j) temp[j] = m[j][j] * m[k][j];
      double dot = m[k][0] * temp[0];
      for (int j = 1; j < k; ++j) dot += m[k][j] * temp[j];
      m[k][k] -= dot;
      for (int i = k + 1; i < 3; ++i) {  // k == 1 only: one term
        double s = m[i][0] * temp[0];
        for (int j = 1; j < k; ++j) s += m[i][j] * temp[j];
        m[i][k] -= s;
      }
    }
    const double akk = m[k][k];
    if (!(akk > 0.0)) return false;
    for (int i = k + 1; i < 3; ++i) m[i][k] /= akk;
  }
  // dst = P I (the transpositions applied in order), then L⁻¹, D⁻¹, L⁻ᵀ per column, then Pᵀ.
  double x[3][3];  // x[row][col]
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) x[r][c] = r == c ? 1.0 : 0.0;
  }
  for (int k = 0; k < 3; ++k) {
    if (perm[k] != k) std::swap(x[k], x[perm[k]]);
  }
  constexpr double kTolerance = std::numeric_limits<double>::min();
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < 3; ++i) {
      const double b = x[i][c];
      for (int r = i + 1; r < 3; ++r) x[r][c] -= b * m[r][i];
    }
    for (int i = 0; i < 3; ++i) {
      if (std::abs(m[i][i]) > kTolerance) {
        x[i][c] /= m[i][i];
      } else {
        x[i][c] = 0.0;
      }
    }
    for (int i = 2; i >= 0; --i) {
      double b = 0.0;
      for (int r = i + 1; r < 3; ++r) b += m[r][i] * x[r][c];
      x[i][c] = x[i][c] - b;
    }
  }
  for (int k = 2; k >= 0; --k) {
    if (perm[k] != k) std::swap(x[k], x[perm[k]]);
  }
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) (*inverse)(r, c) = x[r][c];
  }
  return true;
}

SO3 nearest_so3(const Mat3& R) noexcept {
  const Eigen::Quaterniond q(R);
  if (!q.coeffs().allFinite() || q.norm() < 0.5) return SO3();
  return SO3(q);  // normalises; cannot throw for a finite non-zero q
}

}  // namespace esvo::estimation
