#pragma once
// How much of an interval's events is sensor noise rather than scene signal, read from a camera's
// event maps (the latest event time per pixel).
//
// A moving edge fires runs of neighbouring pixels at nearly the same time; background-activity noise
// and hot pixels fire pixels at random places, most of them with no active neighbour (the
// background-activity filter of Delbruck 2008 rests on the same observation). With noise spread
// uniformly and independently over the sensor at a density rho of active pixels, a noise pixel has no
// active noise neighbour with probability (1 - rho)^8; the isolated pixels counted, taken as noise,
// give the noise pixels n with n (1 - n / pixels)^8 = isolated. That has a root only while noise
// fills fewer than 1/9 of the pixels, and is well conditioned far below it: hence a short window
// (kNoiseWindowUs: 5 % of the pixels at 1 Hz of noise per pixel). Only the latest event per pixel
// is seen: a pixel counts once however often it fired (a hot pixel at 50 Hz is one active pixel).

#include <cstdint>

#include "esvo/frontend/arc_star.hpp"

namespace esvo::frontend {

inline constexpr std::int64_t kNoiseWindowUs = 50'000;

struct PixelActivity {
  std::uint32_t pixels = 0;    // the sensor's pixels
  std::uint32_t active = 0;    // pixels whose latest event lies in [begin_us, end_us)
  std::uint32_t isolated = 0;  // of them, those none of whose 8 neighbours is active
  // The active pixels that the noise model attributes to noise (<= active; all of them when the
  // model has no root).
  [[nodiscard]] double noise_pixels() const noexcept;
};

// Scans the whole map (well under a millisecond on a 640x480 sensor): meant for the occasional
// interval, not per event.
[[nodiscard]] PixelActivity pixel_activity(const ArcStarDetector& maps, std::int64_t begin_us, std::int64_t end_us);

}  // namespace esvo::frontend
