// Geometry: camera models (none / radtan / equidistant): project∘unproject round trip over a pixel
// grid, and the projection against OpenCV's (cv::projectPoints, cv::fisheye::projectPoints).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "esvo/common/error.hpp"
#include "esvo/geometry/camera.hpp"

namespace esvo {
namespace {

// Real calibrations: MVSEC indoor_flying left DAVIS (equidistant) and DSEC zurich_city_04 left event
// camera (radtan), plus the same DSEC intrinsics without distortion.
CameraModel mvsec_left() {
  return {{346, 260},
          {226.38018519795807, 226.15002947047415, 173.6470807871759, 133.73271487507847},
          DistortionModel::Equidistant,
          {-0.048031442223833355, 0.011330957517194437, -0.055378166304281135, 0.021500973881459395}};
}
CameraModel dsec_left() {
  return {{640, 480},
          {553.4686750102932, 553.3994078799127, 346.65339162053317, 216.52092103243012},
          DistortionModel::RadTan,
          {-0.09356476362537607, 0.19445779814646236, 7.642434980998821e-05, 0.0019563864604273664}};
}
CameraModel pinhole() {
  return {{640, 480},
          {553.4686750102932, 553.3994078799127, 346.65339162053317, 216.52092103243012},
          DistortionModel::None,
          {0, 0, 0, 0}};
}

struct Named {
  std::string name;
  CameraModel camera;
};
std::vector<Named> cameras() {
  return {{"mvsec_equidistant", mvsec_left()}, {"dsec_radtan", dsec_left()}, {"pinhole", pinhole()}};
}

// Every 4th pixel, plus the last row and column (the corners are where distortion is largest).
std::vector<Vec2> pixel_grid(const SensorSize& s) {
  std::vector<Vec2> px;
  std::vector<int> xs, ys;
  for (int x = 0; x < s.width_px; x += 4) xs.push_back(x);
  for (int y = 0; y < s.height_px; y += 4) ys.push_back(y);
  xs.push_back(s.width_px - 1);
  ys.push_back(s.height_px - 1);
  for (const int y : ys) {
    for (const int x : xs) px.emplace_back(x, y);
  }
  return px;
}

TEST(CameraModel, UnprojectThenProjectIsIdentityOverTheSensor) {
  for (const auto& [name, cam] : cameras()) {
    double worst = 0.0;
    int failed = 0;
    for (const Vec2& px : pixel_grid(cam.size())) {
      const auto ray = cam.unproject(px);
      if (!ray) {
        ++failed;
        continue;
      }
      EXPECT_EQ(ray->z(), 1.0);
      for (const double depth : {0.3, 7.0}) {
        const auto back = cam.project(depth * *ray);
        ASSERT_TRUE(back.has_value()) << name;
        worst = std::max(worst, (*back - px).norm());
      }
    }
    EXPECT_EQ(failed, 0) << name << ": unproject failed inside the sensor";
    EXPECT_LT(worst, 1e-6) << name;
  }
}

TEST(CameraModel, ProjectThenUnprojectGivesTheRay) {
  for (const auto& [name, cam] : cameras()) {
    for (const Vec2& ab : {Vec2(0.0, 0.0), Vec2(0.1, -0.05), Vec2(-0.4, 0.3), Vec2(0.5, 0.4)}) {
      const Vec3 p(ab.x() * 2.0, ab.y() * 2.0, 2.0);
      const auto px = cam.project(p);
      ASSERT_TRUE(px.has_value());
      const auto ray = cam.unproject(*px);
      ASSERT_TRUE(ray.has_value()) << name;
      EXPECT_LT((ray->head<2>() - ab).norm(), 1e-9) << name << " at " << ab.transpose();
    }
  }
}

TEST(CameraModel, DistortUndistortRoundTrip) {
  for (const auto& [name, cam] : cameras()) {
    for (double a = -0.6; a <= 0.6; a += 0.1) {
      for (double b = -0.45; b <= 0.45; b += 0.09) {
        const Vec2 ab(a, b);
        const auto back = cam.undistort(cam.distort(ab));
        ASSERT_TRUE(back.has_value()) << name << " " << ab.transpose();
        EXPECT_LT((*back - ab).norm(), 1e-10) << name << " " << ab.transpose();
      }
    }
  }
}

TEST(CameraModel, PointsBehindTheCameraDoNotProject) {
  const CameraModel cam = dsec_left();
  EXPECT_FALSE(cam.project(Vec3(0.1, 0.1, 0.0)).has_value());
  EXPECT_FALSE(cam.project(Vec3(0.1, 0.1, -1.0)).has_value());
  EXPECT_FALSE(cam.project(Vec3(0.1, 0.1, std::nan(""))).has_value());
  EXPECT_TRUE(cam.project(Vec3(0.1, 0.1, 1e-3)).has_value());
}

TEST(CameraModel, PrincipalPointAndInImage) {
  for (const auto& [name, cam] : cameras()) {
    const auto px = cam.project(Vec3(0, 0, 3));
    ASSERT_TRUE(px.has_value());
    EXPECT_LT((*px - Vec2(cam.intrinsics().cx, cam.intrinsics().cy)).norm(), 1e-12) << name;
    EXPECT_TRUE(cam.in_image(Vec2(-0.5, -0.5)));
    EXPECT_FALSE(cam.in_image(Vec2(-0.51, 0.0)));
    EXPECT_TRUE(cam.in_image(Vec2(cam.size().width_px - 0.51, 0.0)));
    EXPECT_FALSE(cam.in_image(Vec2(cam.size().width_px - 0.5, 0.0)));
    EXPECT_FALSE(cam.in_image(Vec2(2.0, 2.0), 3.0));
  }
}

TEST(CameraModel, RejectsInvalidParameters) {
  EXPECT_THROW(CameraModel({0, 10}, {100, 100, 5, 5}, DistortionModel::None, {}), Error);
  EXPECT_THROW(CameraModel({10, 10}, {-100, 100, 5, 5}, DistortionModel::None, {}), Error);
  EXPECT_THROW(CameraModel({10, 10}, {100, std::nan(""), 5, 5}, DistortionModel::None, {}), Error);
  EXPECT_THROW(CameraModel({10, 10}, {100, 100, 5, 5}, DistortionModel::RadTan, {0, INFINITY, 0, 0}), Error);
  EXPECT_EQ(distortion_name(DistortionModel::Equidistant), "equidistant");
  EXPECT_EQ(distortion_name(DistortionModel::RadTan), "radtan");
  EXPECT_EQ(distortion_name(DistortionModel::None), "none");
}

// Our projection against OpenCV's over rays through the whole sensor and a bit beyond.
TEST(CameraModel, ProjectMatchesOpenCv) {
  for (const auto& [name, cam] : cameras()) {
    std::vector<cv::Point3d> object;
    for (const Vec2& px : pixel_grid(cam.size())) {
      const auto ray = cam.unproject(px);
      ASSERT_TRUE(ray.has_value());
      object.emplace_back(1.7 * ray->x(), 1.7 * ray->y(), 1.7);
    }
    const auto& K = cam.intrinsics();
    const cv::Matx33d K_cv(K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1);
    const cv::Vec4d D(cam.coeffs()[0], cam.coeffs()[1], cam.coeffs()[2], cam.coeffs()[3]);
    std::vector<cv::Point2d> image;
    const cv::Vec3d zero(0, 0, 0);
    if (cam.distortion() == DistortionModel::Equidistant) {
      cv::fisheye::projectPoints(object, image, zero, zero, K_cv, D);
    } else if (cam.distortion() == DistortionModel::RadTan) {
      cv::projectPoints(object, zero, zero, K_cv, D, image);
    } else {
      cv::projectPoints(object, zero, zero, K_cv, cv::noArray(), image);
    }
    ASSERT_EQ(image.size(), object.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < object.size(); ++i) {
      const auto ours = cam.project(Vec3(object[i].x, object[i].y, object[i].z));
      ASSERT_TRUE(ours.has_value());
      worst = std::max(worst, (*ours - Vec2(image[i].x, image[i].y)).norm());
    }
    EXPECT_LT(worst, 1e-6) << name;
  }
}

}  // namespace
}  // namespace esvo
