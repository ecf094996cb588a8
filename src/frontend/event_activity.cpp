#include "esvo/frontend/event_activity.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace esvo::frontend {

double PixelActivity::noise_pixels() const noexcept {
  if (pixels == 0 || isolated == 0) return 0.0;
  // n noise pixels leave g(n) = n (1 - n / pixels)^8 of them isolated; g rises up to n = pixels / 9.
  // The root of g(n) = isolated on [isolated, pixels / 9] by bisection (g is increasing there); with
  // more isolated pixels than g can give, all active pixels are taken to be noise.
  const double p = pixels;
  const double iso = isolated;
  const auto g = [p](double n) { return n * std::pow(1.0 - n / p, 8); };
  double lo = iso;
  double hi = p / 9.0;
  if (lo >= hi || g(hi) <= iso) return active;
  for (int i = 0; i < 60 && hi - lo > 0.25; ++i) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) < iso ? lo : hi) = mid;
  }
  return std::min(0.5 * (lo + hi), static_cast<double>(active));
}

PixelActivity pixel_activity(const ArcStarDetector& maps, std::int64_t begin_us, std::int64_t end_us) {
  const int w = maps.sensor().width_px;
  const int h = maps.sensor().height_px;
  PixelActivity a;
  a.pixels = static_cast<std::uint32_t>(w) * static_cast<std::uint32_t>(h);
  // One row of activity flags with a zero border, three rows at a time.
  const auto stride = static_cast<std::size_t>(w) + 2;
  std::vector<std::uint8_t> on(3 * stride, 0);
  const auto fill = [&](int y, std::uint8_t* row) {
    std::fill(row, row + stride, std::uint8_t{0});
    if (y < 0 || y >= h) return;
    const std::size_t base = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    for (int x = 0; x < w; ++x) {
      const std::int64_t t = maps.t_latest(base + static_cast<std::size_t>(x));
      row[x + 1] = static_cast<std::uint8_t>(t >= begin_us && t < end_us);
    }
  };
  std::uint8_t* above = on.data();
  std::uint8_t* mid = above + stride;
  std::uint8_t* below = mid + stride;
  fill(-1, above);
  fill(0, mid);
  for (int y = 0; y < h; ++y) {
    fill(y + 1, below);
    for (std::size_t x = 1; x <= static_cast<std::size_t>(w); ++x) {
      if (mid[x] == 0) continue;
      ++a.active;
      const int neighbours =
          above[x - 1] + above[x] + above[x + 1] + mid[x - 1] + mid[x + 1] + below[x - 1] + below[x] + below[x + 1];
      if (neighbours == 0) ++a.isolated;
    }
    std::uint8_t* t = above;
    above = mid;
    mid = below;
    below = t;
  }
  return a;
}

}  // namespace esvo::frontend
