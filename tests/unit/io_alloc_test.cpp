// The readers allocate nothing per chunk once warmed up (their block buffers are allocated at open and
// the caller's chunk buffers keep their capacity). Counted through a replaced global operator new;
// HDF5's own C allocations (malloc) are not counted.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "esvo/io/hdf5_events.hpp"
#include "support/h5_fixtures.hpp"
#include "support/temp_dir.hpp"

namespace {
std::atomic<std::uint64_t> g_news{0};
}  // namespace

void* operator new(std::size_t n) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace esvo::io {
namespace {

EventChunk uniform_events(std::size_t n, std::int64_t t0) {
  EventChunk e;
  for (std::size_t i = 0; i < n; ++i) {
    e.push_back({t0 + static_cast<std::int64_t>(i / 3), static_cast<std::uint16_t>(i % 346),
                 static_cast<std::uint16_t>(i % 260), static_cast<std::int8_t>(i % 2 ? 1 : -1)});
  }
  return e;
}

std::uint64_t news_while_reading(StereoEventSource& src) {
  StereoEventChunk c;
  c.left.reserve(1 << 16);
  c.right.reserve(1 << 16);
  const TimeWindow span = src.info().span;
  src.read({span.begin_us, span.begin_us + 7000}, &c);  // warm-up: the first block loads
  const std::uint64_t before = g_news.load();
  std::size_t events = 0;
  for (std::int64_t t = span.begin_us + 7000; t < span.end_us; t += 7000) {
    src.read({t, t + 7000}, &c);
    events += c.left.size();
  }
  EXPECT_GT(events, 50'000U);
  return g_news.load() - before;
}

TEST(ReaderAllocations, NoneAfterWarmUpMvsecAndDsec) {
  test::TempDir dir("esvo_io_alloc");
  const EventChunk l = uniform_events(90'000, 1'504'645'177'500'000);
  const EventChunk r = uniform_events(80'000, 1'504'645'177'500'010);
  test::h5::write_mvsec_data(dir / "a_data.hdf5", test::h5::mvsec_rows(l), test::h5::mvsec_rows(r));
  MvsecEventsOptions mo;
  mo.file = dir / "a_data.hdf5";
  mo.block_rows = 4096;
  auto mvsec = open_mvsec_events(mo);
  EXPECT_EQ(news_while_reading(*mvsec), 0U);

  test::h5::DsecLayout layout;
  layout.t_offset_us = 1'504'645'177'000'000;
  layout.chunk_rows = 4096;
  test::h5::write_dsec_events(dir / "l.h5", l, layout);
  test::h5::write_dsec_events(dir / "r.h5", r, layout);
  DsecEventsOptions d;
  d.left_file = dir / "l.h5";
  d.right_file = dir / "r.h5";
  auto dsec = open_dsec_events(d);
  EXPECT_EQ(news_while_reading(*dsec), 0U);
}

}  // namespace
}  // namespace esvo::io
