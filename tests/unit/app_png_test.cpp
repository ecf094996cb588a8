// The debug frames' PNG encoder against an independent decoder (OpenCV's imgcodecs).
#include <gtest/gtest.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "app/png.hpp"
#include "esvo/common/error.hpp"
#include "esvo/common/rng.hpp"

namespace esvo::app {
namespace {

TEST(Png, DecodesToTheSamePixels) {
  // Random pixels (every byte value, no smooth run that would hide a swapped channel or row), read
  // through a view whose rows are further apart than its width (stride != 3 * width).
  Rng rng(3);
  cv::Mat big(41, 67, CV_8UC3);
  for (int y = 0; y < big.rows; ++y) {
    for (int x = 0; x < big.cols; ++x) {
      for (int c = 0; c < 3; ++c) big.at<cv::Vec3b>(y, x)[c] = static_cast<std::uint8_t>(rng.uniform_index(256));
    }
  }
  const cv::Mat view = big(cv::Rect(5, 3, 53, 37));
  ASSERT_NE(view.step[0], static_cast<std::size_t>(3 * view.cols));
  const std::vector<unsigned char> png = encode_png_bgr(view.ptr<std::uint8_t>(0), view.cols, view.rows, view.step[0]);
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(png[0], 0x89);
  EXPECT_EQ(png[1], 'P');
  const cv::Mat back = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(back.empty());
  ASSERT_EQ(back.type(), CV_8UC3);
  ASSERT_EQ(back.size(), view.size());
  EXPECT_EQ(cv::norm(back, view, cv::NORM_INF), 0.0);
}

TEST(Png, EmptyImageIsAnError) {
  const std::uint8_t pixel[3] = {1, 2, 3};
  EXPECT_THROW((void)encode_png_bgr(pixel, 0, 1, 3), Error);
  EXPECT_THROW((void)encode_png_bgr(pixel, 1, 0, 3), Error);
}

}  // namespace
}  // namespace esvo::app
