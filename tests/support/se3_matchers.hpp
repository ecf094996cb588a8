#pragma once
// NaN-safe gmock matchers and error measures for poses.
//
//   EXPECT_THAT(T_est, SE3Near(T_true, /*max_translation_m=*/1e-3, /*max_rotation_rad=*/1e-4));

#include <gmock/gmock.h>

#include <cmath>
#include <limits>
#include <ostream>
#include <sstream>

#include "esvo/geometry/se3.hpp"

namespace esvo::test {

// |t_a - t_b| (metres); +inf if either is not finite.
inline double translation_error_m(const SE3& a, const SE3& b) {
  const double e = (a.translation() - b.translation()).norm();
  return std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
}
// Angle of R_a R_bᵀ (radians); +inf if either is not finite.
inline double rotation_error_rad(const SE3& a, const SE3& b) {
  if (!a.so3().quaternion().coeffs().allFinite() || !b.so3().quaternion().coeffs().allFinite())
    return std::numeric_limits<double>::infinity();
  return (a.so3() * b.so3().inverse()).angle();
}
inline bool is_finite_pose(const SE3& T) {
  return T.translation().allFinite() && T.so3().quaternion().coeffs().allFinite();
}

inline std::ostream& print_pose(std::ostream& os, const SE3& T) {
  const auto& q = T.so3().quaternion();
  return os << "t=(" << T.translation().transpose() << ") q(wxyz)=(" << q.w() << " " << q.x() << " " << q.y() << " "
            << q.z() << ")";
}

MATCHER_P3(SE3Near, expected, max_translation_m, max_rotation_rad, "") {
  const SE3& actual = arg;
  const double et = translation_error_m(actual, expected);
  const double er = rotation_error_rad(actual, expected);
  if (et <= max_translation_m && er <= max_rotation_rad) return true;  // false on NaN
  std::ostringstream os;
  os << "translation error " << et << " m (max " << max_translation_m << "), rotation error " << er << " rad (max "
     << max_rotation_rad << "); actual ";
  print_pose(os, actual) << ", expected ";
  print_pose(os, expected);
  *result_listener << os.str();
  return false;
}

}  // namespace esvo::test
