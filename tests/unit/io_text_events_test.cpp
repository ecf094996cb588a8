// Plain-text ECD events: exact timestamps, round-trip of the text, validation errors naming file:line.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "esvo/common/error.hpp"
#include "esvo/io/text_events.hpp"
#include "support/temp_dir.hpp"

namespace esvo::io {
namespace {

std::filesystem::path write(const test::TempDir& dir, const std::string& name, const std::string& text) {
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p;
}

TEST(TextEvents, ParsesExactlyAndPrintsTheInputText) {
  test::TempDir dir;
  const auto p =
      write(dir, "ev.txt", "# comment\n43.499029000 61 31 1\n\n43.499039001 181 102 0\r\n43.5 7 8 1\n44 0 0 0\n");
  const TextEvents ev = read_text_events(p);
  ASSERT_EQ(ev.size(), 4u);
  EXPECT_EQ(ev.t_ns[0], 43'499'029'000);
  EXPECT_EQ(ev.t_ns[1], 43'499'039'001);
  EXPECT_EQ(ev.t_ns[2], 43'500'000'000);
  EXPECT_EQ(ev.format_time(0), "43.499029000");
  EXPECT_EQ(ev.format_time(1), "43.499039001");
  EXPECT_EQ(ev.format_time(2), "43.5");
  EXPECT_EQ(ev.format_time(3), "44");
  EXPECT_EQ(ev.x[1], 181);
  EXPECT_EQ(ev.y[1], 102);
  EXPECT_EQ(ev.polarity[0], 1);
  EXPECT_EQ(ev.polarity[1], -1);
  EXPECT_EQ(ev.extent, (SensorSize{182, 103}));
  const EventChunk c = ev.to_chunk_us();
  EXPECT_EQ(c.t_us[0], 43'499'029);
  EXPECT_EQ(c.t_us[1], 43'499'039);  // 001 ns rounds down
}

TEST(TextEvents, MicrosecondRoundingHalfAwayFromZero) {
  test::TempDir dir;
  const auto p = write(dir, "ev.txt", "-0.0000015 1 1 1\n0.0000005 1 1 1\n0.0000014994 1 1 0\n");
  const EventChunk c = read_text_events(p).to_chunk_us();
  EXPECT_EQ(c.t_us[0], -2);
  EXPECT_EQ(c.t_us[1], 1);
  EXPECT_EQ(c.t_us[2], 1);
}

TEST(TextEvents, ErrorsNameFileAndLine) {
  test::TempDir dir;
  struct Case {
    std::string text;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {"0.1 1 1 1\n0.2 1 1\n", "bad.txt:2"},
      {"0.1 1 1 2\n", "polarity"},
      {"0.2 1 1 1\n0.1 1 1 1\n", "earlier"},
      {"abc 1 1 1\n", "timestamp"},
      {"0.1 -1 1 1\n", "out of range"},
      {"0.1 1.5 1 1\n", "integers"},
      {"0.1 240 1 1\n", "outside the 240x180 sensor"},
  };
  for (const Case& c : cases) {
    const auto p = write(dir, "bad.txt", c.text);
    try {
      (void)read_text_events(p, SensorSize{240, 180});
      ADD_FAILURE() << "no error for: " << c.text;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find(c.needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.txt"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW((void)read_text_events(dir / "missing.txt"), IoError);
}

TEST(TextEvents, MonocularSource) {
  test::TempDir dir;
  const auto p = write(dir, "ev.txt", "1.000001 1 2 1\n1.000002 3 4 0\n1.000010 5 6 1\n");
  auto src = make_text_event_source(p, SensorSize{10, 10});
  EXPECT_EQ(src->info().sensor, (SensorSize{10, 10}));
  EXPECT_EQ(src->info().span, (TimeWindow{1'000'001, 1'000'011}));
  StereoEventChunk chunk;
  ASSERT_TRUE(src->read(TimeWindow{1'000'000, 1'000'005}, &chunk));
  EXPECT_EQ(chunk.left.size(), 2u);
  EXPECT_TRUE(chunk.right.empty());
}

}  // namespace
}  // namespace esvo::io
