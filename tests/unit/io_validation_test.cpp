// Bad input to the event readers: each case gives one IoError / DataError whose one-line message names
// the file and the dataset (issue 3, item 8).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>

#include "esvo/common/error.hpp"
#include "esvo/io/hdf5_events.hpp"
#include "support/h5_fixtures.hpp"
#include "support/temp_dir.hpp"

namespace esvo::io {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

using Rows = std::vector<test::h5::MvsecRow>;

Rows good_rows(std::size_t n, double t0 = 100.0) {
  Rows r;
  for (std::size_t i = 0; i < n; ++i) r.push_back({double(i % 346), double(i % 260), t0 + 1e-4 * double(i), 1.0});
  return r;
}

std::unique_ptr<StereoEventSource> open_mvsec(const fs::path& p, UnsortedPolicy policy = UnsortedPolicy::Error,
                                              std::size_t block = 1 << 16) {
  MvsecEventsOptions o;
  o.file = p;
  o.unsorted_policy = policy;
  o.block_rows = block;
  return open_mvsec_events(o);
}

// Opens and reads everything; returns the message of the esvo::Error of type E it throws.
template <class E>
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one-line message expected: " << msg;
    return msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "unexpected exception type: " << e.what();
    return {};
  }
  ADD_FAILURE() << "no exception";
  return {};
}

void read_all(StereoEventSource& s) {
  StereoEventChunk c;
  ChunkCursor cursor(s, 1000, s.info().span);
  while (cursor.next(&c)) {
  }
}

class Validation : public ::testing::Test {
 protected:
  test::TempDir dir_{"esvo_io_validation"};
  fs::path mvsec_ = dir_ / "seq_data.hdf5";
};

TEST_F(Validation, MissingFile) {
  const auto msg = error_of<IoError>([&] { (void)open_mvsec(dir_ / "nope_data.hdf5"); });
  EXPECT_THAT(msg, AllOf(HasSubstr("nope_data.hdf5"), HasSubstr("not found")));
}

TEST_F(Validation, MissingDataset) {
  {
    test::h5::Writer w(mvsec_);
    const Rows r = good_rows(10);
    w.write("/davis/left/events", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {r.size(), 4}, r.data());
  }
  const auto msg = error_of<IoError>([&] { (void)open_mvsec(mvsec_); });
  EXPECT_THAT(msg, AllOf(HasSubstr(mvsec_.string()), HasSubstr("/davis/right/events"), HasSubstr("not found")));
}

TEST_F(Validation, WrongDtypeAndShape) {
  {
    test::h5::Writer w(mvsec_);
    std::vector<std::int32_t> v(40, 1);
    w.write("/davis/left/events", H5T_STD_I32LE, H5T_NATIVE_INT32, {10, 4}, v.data());
    const Rows r = good_rows(10);
    w.write("/davis/right/events", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {r.size(), 4}, r.data());
  }
  EXPECT_THAT(error_of<IoError>([&] { (void)open_mvsec(mvsec_); }),
              AllOf(HasSubstr(mvsec_.string()), HasSubstr("/davis/left/events"), HasSubstr("int32 (10, 4)"),
                    HasSubstr("expected float64 (N, 4)")));
  {
    test::h5::Writer w(mvsec_);
    std::vector<double> v(30, 1.0);
    w.write_f64("/davis/left/events", {10, 3}, v);
    w.write_f64("/davis/right/events", {10, 3}, v);
  }
  EXPECT_THAT(error_of<IoError>([&] { (void)open_mvsec(mvsec_); }), HasSubstr("float64 (10, 3)"));
}

TEST_F(Validation, PixelOutsideTheSensor) {
  Rows l = good_rows(100);
  l[57][0] = 346.0;  // x == width
  test::h5::write_mvsec_data(mvsec_, l, good_rows(5));
  auto src = open_mvsec(mvsec_);
  EXPECT_THAT(error_of<DataError>([&] { read_all(*src); }),
              AllOf(HasSubstr(mvsec_.string()), HasSubstr("/davis/left/events"), HasSubstr("row 57"),
                    HasSubstr("outside the 346x260 sensor")));
  src.reset();  // HDF5 cannot re-create a file that is still open
  Rows r = good_rows(100);
  r[3][1] = -1.0;
  test::h5::write_mvsec_data(mvsec_, good_rows(5), r);
  auto src2 = open_mvsec(mvsec_);
  EXPECT_THAT(error_of<DataError>([&] { read_all(*src2); }),
              AllOf(HasSubstr("/davis/right/events"), HasSubstr("row 3")));
  src2.reset();
  Rows h = good_rows(10);
  h[4][0] = 2.5;  // not a pixel
  test::h5::write_mvsec_data(mvsec_, h, good_rows(5));
  auto src3 = open_mvsec(mvsec_);
  EXPECT_THAT(error_of<DataError>([&] { read_all(*src3); }), HasSubstr("not integer-valued"));
}

TEST_F(Validation, NanAndInfinity) {
  Rows l = good_rows(100);
  l[40][2] = std::numeric_limits<double>::quiet_NaN();
  test::h5::write_mvsec_data(mvsec_, l, good_rows(5));
  auto src = open_mvsec(mvsec_);
  EXPECT_THAT(error_of<DataError>([&] { read_all(*src); }),
              AllOf(HasSubstr("/davis/left/events"), HasSubstr("row 40"), HasSubstr("non-finite")));
  src.reset();
  l = good_rows(100);
  l[41][0] = std::numeric_limits<double>::infinity();
  test::h5::write_mvsec_data(mvsec_, l, good_rows(5));
  auto src2 = open_mvsec(mvsec_);
  EXPECT_THAT(error_of<DataError>([&] { read_all(*src2); }), AllOf(HasSubstr("row 41"), HasSubstr("non-finite")));
  // In the last row it is found when the span is computed at open.
  src2.reset();
  l = good_rows(100);
  l[99][2] = std::numeric_limits<double>::infinity();
  test::h5::write_mvsec_data(mvsec_, l, good_rows(5));
  EXPECT_THAT(error_of<DataError>([&] { (void)open_mvsec(mvsec_); }), HasSubstr("row 99"));
}

TEST_F(Validation, DecreasingTimestampsErrorPolicy) {
  Rows l = good_rows(1000);
  l[500][2] = l[400][2];  // jumps back
  test::h5::write_mvsec_data(mvsec_, l, good_rows(5));
  auto src = open_mvsec(mvsec_);
  EXPECT_THAT(error_of<DataError>([&] { read_all(*src); }), AllOf(HasSubstr("/davis/left/events"), HasSubstr("row 500"),
                                                                  HasSubstr("decrease"), HasSubstr("unsorted_policy")));
}

TEST_F(Validation, DecreasingTimestampsDropPolicyCountsAndIsScheduleIndependent) {
  Rows l = good_rows(3000);
  // Three events jump back; a dropped event must not hide the following (sorted) ones.
  l[500][2] = l[400][2];
  l[1700][2] = l[1000][2];
  l[1701][2] = l[1000][2];
  test::h5::write_mvsec_data(mvsec_, l, good_rows(5));
  std::vector<std::int64_t> expected;
  for (std::size_t i = 0; i < l.size(); ++i) {
    if (i != 500 && i != 1700 && i != 1701) expected.push_back(std::llround(l[i][2] * 1e6));
  }
  for (std::int64_t chunk_us : {1000, 7000, 50000}) {
    for (std::size_t block : {std::size_t{64}, std::size_t{1} << 16}) {
      auto src = open_mvsec(mvsec_, UnsortedPolicy::Drop, block);
      ChunkCursor cursor(*src, chunk_us, src->info().span);
      StereoEventChunk c;
      std::vector<std::int64_t> got;
      while (cursor.next(&c)) got.insert(got.end(), c.left.t_us.begin(), c.left.t_us.end());
      EXPECT_EQ(got, expected) << chunk_us << " " << block;
      EXPECT_EQ(src->counters().dropped_unsorted, 3U) << chunk_us << " " << block;
    }
  }
}

TEST_F(Validation, TruncatedAndCorruptFiles) {
  test::h5::write_mvsec_data(mvsec_, good_rows(20000), good_rows(20000));
  const auto size = fs::file_size(mvsec_);
  const auto cut = dir_ / "cut_data.hdf5";
  fs::copy_file(mvsec_, cut);
  test::h5::truncate_file(cut, size / 2);
  const auto m1 = error_of<IoError>([&] {
    auto s = open_mvsec(cut);
    read_all(*s);
  });
  EXPECT_THAT(m1, AllOf(HasSubstr(cut.string()), HasSubstr("truncated or corrupt")));
  const auto bad_sig = dir_ / "sig_data.hdf5";
  fs::copy_file(mvsec_, bad_sig);
  test::h5::overwrite_bytes(bad_sig, 0, 4, 'x');
  EXPECT_THAT(error_of<IoError>([&] { (void)open_mvsec(bad_sig); }),
              AllOf(HasSubstr(bad_sig.string()), HasSubstr("not an HDF5 file")));
  const auto bad_sb = dir_ / "sb_data.hdf5";
  fs::copy_file(mvsec_, bad_sb);
  test::h5::overwrite_bytes(bad_sb, 8, 64, '\xff');
  EXPECT_THAT(error_of<IoError>([&] { (void)open_mvsec(bad_sb); }), HasSubstr(bad_sb.string()));
}

// ---- DSEC ------------------------------------------------------------------------------------------

EventChunk dsec_events(std::size_t n) {
  EventChunk e;
  for (std::size_t i = 0; i < n; ++i) {
    e.push_back({static_cast<std::int64_t>(1000 + 3 * i), static_cast<std::uint16_t>(i % 640),
                 static_cast<std::uint16_t>(i % 480), static_cast<std::int8_t>(i % 2 ? 1 : -1)});
  }
  return e;
}

std::unique_ptr<StereoEventSource> open_dsec(const fs::path& l, const fs::path& r) {
  DsecEventsOptions o;
  o.left_file = l;
  o.right_file = r;
  return open_dsec_events(o);
}

TEST_F(Validation, DsecWrongDtypeLengthAndRange) {
  const auto good = dir_ / "good.h5";
  test::h5::write_dsec_events(good, dsec_events(100));
  const auto bad = dir_ / "bad.h5";
  {
    test::h5::Writer w(bad);
    std::vector<double> x(100, 1.0);
    std::vector<std::uint16_t> y(100, 1);
    std::vector<std::uint32_t> t(100, 5);
    std::vector<std::uint8_t> p(100, 1);
    w.write("/events/x", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {100}, x.data());
    w.write("/events/y", H5T_STD_U16LE, H5T_NATIVE_UINT16, {100}, y.data());
    w.write("/events/t", H5T_STD_U32LE, H5T_NATIVE_UINT32, {100}, t.data());
    w.write("/events/p", H5T_STD_U8LE, H5T_NATIVE_UINT8, {99}, p.data());
  }
  EXPECT_THAT(error_of<IoError>([&] { (void)open_dsec(good, bad); }),
              AllOf(HasSubstr(bad.string()), HasSubstr("/events/x"), HasSubstr("float64"), HasSubstr("integer")));
  {
    test::h5::Writer w(bad);
    std::vector<std::uint16_t> x(100, 1);
    std::vector<std::uint32_t> t(100, 5);
    std::vector<std::uint8_t> p(99, 1);
    w.write("/events/x", H5T_STD_U16LE, H5T_NATIVE_UINT16, {100}, x.data());
    w.write("/events/y", H5T_STD_U16LE, H5T_NATIVE_UINT16, {100}, x.data());
    w.write("/events/t", H5T_STD_U32LE, H5T_NATIVE_UINT32, {100}, t.data());
    w.write("/events/p", H5T_STD_U8LE, H5T_NATIVE_UINT8, {99}, p.data());
  }
  EXPECT_THAT(error_of<IoError>([&] { (void)open_dsec(good, bad); }),
              AllOf(HasSubstr("/events/p"), HasSubstr("99 rows")));
  EventChunk e = dsec_events(100);
  e.y[77] = 480;
  test::h5::write_dsec_events(bad, e);
  auto src = open_dsec(good, bad);
  EXPECT_THAT(error_of<DataError>([&] { read_all(*src); }),
              AllOf(HasSubstr(bad.string()), HasSubstr("/events/y"), HasSubstr("row 77"), HasSubstr("480")));
  src.reset();
  e = dsec_events(100);
  e.t_us[60] = e.t_us[10];
  test::h5::write_dsec_events(bad, e);
  auto src2 = open_dsec(good, bad);
  EXPECT_THAT(error_of<DataError>([&] { read_all(*src2); }), AllOf(HasSubstr("/events/t"), HasSubstr("row 60")));
  src2.reset();
  fs::remove(bad);
  EXPECT_THAT(error_of<IoError>([&] { (void)open_dsec(good, bad); }), HasSubstr("not found"));
}

// The child half of MissingBloscPlugin: not discovered by ctest (tests/CMakeLists.txt), run by the parent.
TEST(BloscChild, OpenReportsTheMissingPlugin) {
  const char* file = std::getenv("ESVO_BLOSC_CHILD_FILE");
  if (file == nullptr) GTEST_SKIP() << "run by Validation.MissingBloscPluginNamesTheDebianPackage";
  try {
    auto s = open_dsec(file, file);
    read_all(*s);
    std::cout << "NO-ERROR\n";
  } catch (const IoError& e) {
    std::cout << "IOERROR: " << e.what() << "\n";
  }
}

TEST_F(Validation, MissingBloscPluginNamesTheDebianPackage) {
  if (!test::h5::blosc_available()) GTEST_SKIP() << "the Blosc plugin is not installed here";
  const auto f = dir_ / "blosc.h5";
  test::h5::write_dsec_events(f, dsec_events(5000));
  const auto empty = dir_ / "empty_plugins";
  fs::create_directories(empty);
  const auto out = dir_ / "child.txt";
  // HDF5_PLUGIN_PATH replaces the default plugin directory.
  const std::string cmd = "HDF5_PLUGIN_PATH='" + empty.string() + "' ESVO_BLOSC_CHILD_FILE='" + f.string() +
                          "' /proc/" + std::to_string(::getpid()) +
                          "/exe --gtest_filter=BloscChild.OpenReportsTheMissingPlugin >'" + out.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const std::string text = test::slurp(out);
  EXPECT_THAT(text, AllOf(HasSubstr("IOERROR: "), HasSubstr(f.string()), HasSubstr("/events/"),
                          HasSubstr("hdf5-filter-plugin-blosc-serial")))
      << text;
}

}  // namespace
}  // namespace esvo::io
