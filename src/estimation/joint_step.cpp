// The plain C++ twins of the joint-step lane kernels (joint_lanes.hpp; kernels/joint_lanes.inc must equal
// them bit for bit): point by point in input order, each point's terms in the order written here.
#include <algorithm>
#include <cstring>

#include "esvo/estimation/joint_lanes.hpp"
#include "esvo/estimation/small_solve.hpp"

namespace esvo::estimation {
namespace {

// The lane-major layout of JointBlocks::data (kernels/joint_lanes.inc): per group of kLanes points,
// slot s of point k at (group * kBlock + s) * kLanes + k; slots H_XX⁻¹ (9), H_δX (18), b_X (3).
constexpr std::size_t kLanes = 8;
constexpr std::size_t kHi = 0;
constexpr std::size_t kHpX = 9;
constexpr std::size_t kBX = 27;
constexpr std::size_t kBlock = 30;

constexpr int up(int r, int c) noexcept { return r * 6 - r * (r - 1) / 2 + (c - r); }

// Sums of products: three terms left to right, or a0 + (a1 + a2); four as (a0 + a2) + (a1 + a3).
double seq3(double a0, double a1, double a2) noexcept { return (a0 + a1) + a2; }
double half3(double a0, double a1, double a2) noexcept { return a0 + (a1 + a2); }
double pair4(double a0, double a1, double a2, double a3) noexcept { return (a0 + a2) + (a1 + a3); }

// Both rectified views of p and d pred / d p (4×3); false unless z >= kMinProjectionDepthM.
struct Projection {
  double pred[4];
  double J[4][3];
};
bool project(const RectifiedStereoCamera& cam, const double p[3], Projection* out) noexcept {
  const double z = p[2];
  const double inv_z = 1.0 / z;
  const double f = cam.f;
  const double xl = p[0] * inv_z;
  const double xr = (p[0] - cam.baseline_m) * inv_z;
  const double yn = p[1] * inv_z;
  out->pred[0] = f * xl + cam.cx;
  out->pred[1] = f * yn + cam.cy;
  out->pred[2] = f * xr + cam.cx;
  out->pred[3] = out->pred[1];
  const double fz = f * inv_z;
  for (auto& row : out->J) std::fill(row, row + 3, 0.0);
  out->J[0][0] = fz;
  out->J[0][2] = -fz * xl;
  out->J[1][1] = fz;
  out->J[1][2] = -fz * yn;
  out->J[2][0] = fz;
  out->J[2][2] = -fz * xr;
  out->J[3][1] = fz;
  out->J[3][2] = -fz * yn;
  return z >= kMinProjectionDepthM;
}

// One point's blocks: J_δᵀJ_δ (A, a), H_XX, H_δX and b_X.
struct PointTerms {
  double A[21], a[6], HXX[3][3], HpX[6][3], bX[3];
};

// False if the point cannot be projected in either frame.
bool point_terms(const StereoPoint& point, const Vec3& Xi, const RectifiedStereoCamera& cam, const double Rm[3][3],
                 const Vec3& t, PointTerms* out) noexcept {
  const double Xl[3] = {Xi(0), Xi(1), Xi(2)};
  Projection prev, cur;
  const bool valid_prev = project(cam, Xl, &prev);
  double p[3];
  p[0] = seq3(Rm[0][0] * Xl[0], Rm[0][1] * Xl[1], Rm[0][2] * Xl[2]) + t(0);
  p[1] = seq3(Rm[1][0] * Xl[0], Rm[1][1] * Xl[1], Rm[1][2] * Xl[2]) + t(1);
  p[2] = half3(Rm[2][0] * Xl[0], Rm[2][1] * Xl[1], Rm[2][2] * Xl[2]) + t(2);
  const bool valid_cur = project(cam, p, &cur);
  if (!(valid_prev && valid_cur)) return false;
  double r_prev[4], r_cur[4];
  for (int c = 0; c < 4; ++c) {
    r_prev[c] = point.obs_prev(c) - prev.pred[c];
    r_cur[c] = point.obs_cur(c) - cur.pred[c];
  }
  // J_δ = [J_cur | -J_cur p^], J_X = J_cur R.
  const double P[3][3] = {{0.0, -p[2], p[1]}, {p[2], 0.0, -p[0]}, {-p[1], p[0], 0.0}};
  double Jm[4][6], Jp[4][3];
  for (int r = 0; r < 4; ++r) {
    const double n0 = -cur.J[r][0], n1 = -cur.J[r][1], n2 = -cur.J[r][2];
    for (int c = 0; c < 3; ++c) {
      Jm[r][c] = cur.J[r][c];
      Jm[r][3 + c] = seq3(n0 * P[0][c], n1 * P[1][c], n2 * P[2][c]);
      Jp[r][c] = seq3(cur.J[r][0] * Rm[0][c], cur.J[r][1] * Rm[1][c], cur.J[r][2] * Rm[2][c]);
    }
  }
  auto dot4 = [](const double(*L)[6], int i, const double(*M)[6], int j) {
    return pair4(L[0][i] * M[0][j], L[1][i] * M[1][j], L[2][i] * M[2][j], L[3][i] * M[3][j]);
  };
  for (int r = 0; r < 6; ++r) {
    for (int c = r; c < 6; ++c) out->A[up(r, c)] = dot4(Jm, r, Jm, c);
    out->a[r] = pair4(Jm[0][r] * r_cur[0], Jm[1][r] * r_cur[1], Jm[2][r] * r_cur[2], Jm[3][r] * r_cur[3]);
  }
  auto dot4_3 = [](const double(*L)[3], int i, const double(*M)[3], int j) {
    return pair4(L[0][i] * M[0][j], L[1][i] * M[1][j], L[2][i] * M[2][j], L[3][i] * M[3][j]);
  };
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c <= r; ++c) out->HXX[r][c] = dot4_3(prev.J, r, prev.J, c) + dot4_3(Jp, r, Jp, c);
  }
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 3; ++c) {
      out->HpX[r][c] = pair4(Jm[0][r] * Jp[0][c], Jm[1][r] * Jp[1][c], Jm[2][r] * Jp[2][c], Jm[3][r] * Jp[3][c]);
    }
  }
  for (int r = 0; r < 3; ++r) {
    out->bX[r] =
        pair4(prev.J[0][r] * r_prev[0], prev.J[1][r] * r_prev[1], prev.J[2][r] * r_prev[2], prev.J[3][r] * r_prev[3]) +
        pair4(Jp[0][r] * r_cur[0], Jp[1][r] * r_cur[1], Jp[2][r] * r_cur[2], Jp[3][r] * r_cur[3]);
  }
  return true;
}

}  // namespace

bool joint_reduced_system_scalar(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                                 const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t, JointBlocks* blocks,
                                 Mat6* S_out, Vec6* g_out) noexcept {
  const std::size_t n = points.size();
  blocks->points = n;
  blocks->data.resize((n + kLanes - 1) / kLanes * kBlock * kLanes);
  double S[21] = {};
  double g[6] = {};
  double Rm[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Rm[r][c] = R(r, c);
  }
  for (std::size_t i = 0; i < n; ++i) {
    PointTerms q;
    if (!point_terms(points[i], X[i], camera, Rm, t, &q)) return false;
    Mat3 HXX = Mat3::Zero();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c <= r; ++c) HXX(r, c) = q.HXX[r][c];
    }
    Mat3 Hi;
    if (!ldlt_inverse3(HXX, &Hi)) return false;
    // S -= (H_δX H_XX⁻¹) H_δXᵀ, g -= H_δX (H_XX⁻¹ b_X).
    double T[6][3];
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 3; ++c)
        T[r][c] = seq3(q.HpX[r][0] * Hi(0, c), q.HpX[r][1] * Hi(1, c), q.HpX[r][2] * Hi(2, c));
    }
    const double v[3] = {seq3(Hi(0, 0) * q.bX[0], Hi(0, 1) * q.bX[1], Hi(0, 2) * q.bX[2]),
                         seq3(Hi(1, 0) * q.bX[0], Hi(1, 1) * q.bX[1], Hi(1, 2) * q.bX[2]),
                         half3(Hi(2, 0) * q.bX[0], Hi(2, 1) * q.bX[1], Hi(2, 2) * q.bX[2])};
    for (int r = 0; r < 6; ++r) {
      for (int c = r; c < 6; ++c) {
        const double B = seq3(T[r][0] * q.HpX[c][0], T[r][1] * q.HpX[c][1], T[r][2] * q.HpX[c][2]);
        S[up(r, c)] = (S[up(r, c)] + q.A[up(r, c)]) - B;
      }
      const double bb = seq3(q.HpX[r][0] * v[0], q.HpX[r][1] * v[1], q.HpX[r][2] * v[2]);
      g[r] = (g[r] + q.a[r]) - bb;
    }
    double* blk = blocks->data.data() + i / kLanes * kBlock * kLanes + i % kLanes;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) blk[(kHi + static_cast<std::size_t>(r * 3 + c)) * kLanes] = Hi(r, c);
      blk[(kBX + static_cast<std::size_t>(r)) * kLanes] = q.bX[r];
    }
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 3; ++c) blk[(kHpX + static_cast<std::size_t>(r * 3 + c)) * kLanes] = q.HpX[r][c];
    }
  }
  S_out->setZero();
  for (int r = 0; r < 6; ++r) {
    for (int c = r; c < 6; ++c) (*S_out)(r, c) = S[up(r, c)];
    (*g_out)(r) = g[r];
  }
  return true;
}

void joint_back_substitute_scalar(const JointBlocks& blocks, const Vec6& delta, std::vector<Vec3>* dX) {
  dX->resize(blocks.points);
  for (std::size_t i = 0; i < blocks.points; ++i) {
    const double* blk = blocks.data.data() + i / kLanes * kBlock * kLanes + i % kLanes;
    auto at = [&](std::size_t slot) { return blk[slot * kLanes]; };
    double y[3];
    for (std::size_t c = 0; c < 3; ++c) {
      double tk[6];
      for (std::size_t k = 0; k < 6; ++k) tk[k] = at(kHpX + k * 3 + c) * delta(static_cast<Eigen::Index>(k));
      y[c] = at(kBX + c) - ((tk[0] + (tk[2] + tk[4])) + (tk[1] + (tk[3] + tk[5])));
    }
    const double o0 = (at(kHi + 0) * y[0] + at(kHi + 1) * y[1]) + at(kHi + 2) * y[2];
    const double o1 = (at(kHi + 3) * y[0] + at(kHi + 4) * y[1]) + at(kHi + 5) * y[2];
    const double o2 = at(kHi + 6) * y[0] + (at(kHi + 7) * y[1] + at(kHi + 8) * y[2]);
    (*dX)[i] = Vec3(o0, o1, o2);
  }
}

}  // namespace esvo::estimation
