// The cached CI sequences (tests/support/sim_sequences): generated once, then reused as they are.
#include "support/sim_sequences.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "support/temp_dir.hpp"

namespace esvo::test {
namespace {
namespace fs = std::filesystem;

TEST(SimSequences, GeneratedOnceThenReusedUnchanged) {
  const fs::path dir = ensure_sim_sequence("unit_square", 0.2, 5, "mvsec");
  ASSERT_TRUE(fs::exists(dir / "sim.json"));
  ASSERT_TRUE(fs::exists(dir / "unit_square_data.hdf5"));
  ASSERT_TRUE(fs::exists(dir / "groundtruth.tum"));
  const std::string before = slurp(dir / "unit_square_data.hdf5");
  const auto mtime = fs::last_write_time(dir / "sim.json");
  EXPECT_EQ(ensure_sim_sequence("unit_square", 0.2, 5, "mvsec"), dir);
  EXPECT_EQ(fs::last_write_time(dir / "sim.json"), mtime);
  EXPECT_EQ(slurp(dir / "unit_square_data.hdf5"), before);
  // No temporary directories are left behind.
  for (const auto& e : fs::directory_iterator(dir.parent_path())) {
    EXPECT_EQ(e.path().filename().string().find(".unit_square_mvsec_0.2_5.tmp"), std::string::npos) << e.path();
  }
}

}  // namespace
}  // namespace esvo::test
