#pragma once
// Named simulator presets (`esvo-cli simulate --preset NAME`):
//   mvsec_indoor_flying     drone in a furnished room, MVSEC DAVIS pair, one hover per ~15 s (>= 1);
//                           event rate calibrated to MVSEC indoor_flying (README, simulator section)
//   mvsec_indoor_flying_v1  the same before the event-rate calibration (the README's acceptance sequences)
//   mvsec_varied            MVSEC-like, every variation (scene, speed, yaw, lens, rig rotation, noise, hot
//                           pixels, threshold mismatch) drawn from the seed (stream "sim/variation")
//   dsec_driving            car on a curvy built-up street at 5-15 m/s, DSEC event pair
//   dsec_varied             DSEC-like, variations drawn from the seed (speeds up to 20 m/s, turns up to 30 deg/s)
//   tiny_mvsec              CI: small room, larger texture features, slower drone, short hover
//   tiny_dsec               CI: street with larger features, slower car
//   unit_edge               tests: pinhole pair, one straight vertical edge, pure translation along x
//   unit_square             tests: pinhole pair, a bright square, constant velocity

#include <cstdint>
#include <string>
#include <vector>

#include "esvo/sim/options.hpp"
#include "esvo/sim/writers.hpp"

namespace esvo::sim {

[[nodiscard]] const std::vector<std::string>& preset_names();
// Options of preset `name` for a sequence of `duration_s` and simulator seed `seed` (only the *_varied
// presets depend on it); throws ConfigError naming the known presets.
[[nodiscard]] SimOptions preset_options(const std::string& name, double duration_s, std::uint64_t seed);
// The layout a preset is meant for (mvsec_* -> mvsec, dsec_* -> dsec; others mvsec).
[[nodiscard]] OutputFormat preset_format(const std::string& name);

}  // namespace esvo::sim
