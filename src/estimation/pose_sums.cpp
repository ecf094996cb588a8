// The plain C++ twins of the pose-solver lane kernels (pose_lanes.hpp; kernels/pose_lanes.inc must
// equal them bit for bit): point by point in input order, each point's terms in the order written here.
#include <cmath>
#include <limits>

#include "esvo/estimation/pose_lanes.hpp"

namespace esvo::estimation {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// p = R X + t: rows 0 and 1 summed left to right, row 2 as a0 + (a1 + a2).
Vec3 transform(const Mat3& R, const Vec3& t, const Vec3& X) noexcept {
  return Vec3(((R(0, 0) * X(0) + R(0, 1) * X(1)) + R(0, 2) * X(2)) + t(0),
              ((R(1, 0) * X(0) + R(1, 1) * X(1)) + R(1, 2) * X(2)) + t(1),
              (R(2, 0) * X(0) + (R(2, 1) * X(1) + R(2, 2) * X(2))) + t(2));
}

// obs - π(p) of both views and the normalised coordinates; false unless z >= kMinProjectionDepthM.
struct Residual {
  double r[4];
  double inv_z, xl, xr, yn;
};
bool residual(const RectifiedStereoCamera& cam, const Vec3& p, const Vec4& obs, Residual* out) noexcept {
  const double z = p(2);
  out->inv_z = 1.0 / z;
  out->xl = p(0) * out->inv_z;
  out->xr = (p(0) - cam.baseline_m) * out->inv_z;
  out->yn = p(1) * out->inv_z;
  out->r[0] = obs(0) - (cam.f * out->xl + cam.cx);
  out->r[1] = obs(1) - (cam.f * out->yn + cam.cy);
  out->r[2] = obs(2) - (cam.f * out->xr + cam.cx);
  out->r[3] = obs(3) - (cam.f * out->yn + cam.cy);
  return z >= kMinProjectionDepthM;
}

// |r|² as (r0² + r2²) + (r1² + r3²).
double squared_norm4(const double r[4]) noexcept { return (r[0] * r[0] + r[2] * r[2]) + (r[1] * r[1] + r[3] * r[3]); }

constexpr int up(int r, int c) noexcept { return r * 6 - r * (r - 1) / 2 + (c - r); }

// [a, p × a], the cross product as (p1 a2 - p2 a1, p2 a0 - p0 a2, p0 a1 - p1 a0).
void jacobian_row(const Vec3& p, const double a[3], double j[6]) noexcept {
  j[0] = a[0];
  j[1] = a[1];
  j[2] = a[2];
  j[3] = p(1) * a[2] - p(2) * a[1];
  j[4] = p(2) * a[0] - p(0) * a[2];
  j[5] = p(0) * a[1] - p(1) * a[0];
}

}  // namespace

double accumulate_scalar(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const Mat3& R,
                         const Vec3& t, Mat6* H_out, Vec6* b_out) noexcept {
  double H[21] = {};
  double b[6] = {};
  double cost = 0.0;
  const double f = camera.f;
  for (const StereoPoint& point : points) {
    const Vec3 p = transform(R, t, point.X_prev);
    Residual e;
    if (!residual(camera, p, point.obs_cur, &e)) return kInf;
    const double* r = e.r;
    const double fz = f * e.inv_z;
    const double a_lu[3] = {fz, 0.0, -fz * e.xl};
    const double a_v[3] = {0.0, fz, -fz * e.yn};
    const double a_ru[3] = {fz, 0.0, -fz * e.xr};
    double j_lu[6], j_v[6], j_ru[6];
    jacobian_row(p, a_lu, j_lu);
    jacobian_row(p, a_v, j_v);
    jacobian_row(p, a_ru, j_ru);
    cost += ((r[0] * r[0] + r[1] * r[1]) + r[2] * r[2]) + r[3] * r[3];
    for (int rr = 0; rr < 6; ++rr) {
      for (int c = rr; c < 6; ++c) H[up(rr, c)] += (j_lu[rr] * j_lu[c] + 2.0 * j_v[rr] * j_v[c]) + j_ru[rr] * j_ru[c];
    }
    const double r_vv = r[1] + r[3];
    for (int rr = 0; rr < 6; ++rr) b[rr] += (j_lu[rr] * r[0] + j_v[rr] * r_vv) + j_ru[rr] * r[2];
  }
  H_out->setZero();
  for (int rr = 0; rr < 6; ++rr) {
    for (int c = rr; c < 6; ++c) (*H_out)(rr, c) = H[up(rr, c)];
    (*b_out)(rr) = b[rr];
  }
  return std::isfinite(cost) ? cost : kInf;
}

double cost_scalar(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const Mat3& R,
                   const Vec3& t) noexcept {
  double cost = 0.0;
  for (const StereoPoint& point : points) {
    Residual e;
    if (!residual(camera, transform(R, t, point.X_prev), point.obs_cur, &e)) return kInf;
    cost += squared_norm4(e.r);
  }
  return std::isfinite(cost) ? cost : kInf;
}

double joint_cost_scalar(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                         const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t) noexcept {
  double cost = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    Residual prev, cur;
    const bool valid_prev = residual(camera, X[i], points[i].obs_prev, &prev);
    const bool valid_cur = residual(camera, transform(R, t, X[i]), points[i].obs_cur, &cur);
    if (!(valid_prev && valid_cur)) return kInf;
    cost = (cost + squared_norm4(prev.r)) + squared_norm4(cur.r);
  }
  return std::isfinite(cost) ? cost : kInf;
}

}  // namespace esvo::estimation
