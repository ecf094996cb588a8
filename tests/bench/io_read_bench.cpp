// Reader throughput (events/s, one core) for MVSEC (float64 N x 4, contiguous) and DSEC (Blosc-zstd
// chunked 1-D arrays), on random events written in the exact layouts; and peak RSS of a full read of
// files of 1x and 10x the length, each in its own child process (wait4 -> ru_maxrss).
//
//   ./build/tests/io_read_bench [--events_per_camera=N] [benchmark flags]
// The files go to $TMPDIR (or /tmp) and are removed at the end.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "esvo/common/rng.hpp"
#include "esvo/io/hdf5_events.hpp"
#include "support/h5_fixtures.hpp"
#include "support/temp_dir.hpp"

namespace {
namespace fs = std::filesystem;
using namespace esvo;

std::size_t g_events = 5'000'000;  // per camera, 1x
fs::path g_dir;

// ~3 M events/s per camera: dt in {0, 1} µs with probability 0.7 / 0.3 gives duplicates, like real data.
EventChunk random_events(std::uint64_t seed, std::size_t n, std::int64_t t0, SensorSize s) {
  Rng rng = Rng::derive(seed, "io_read_bench");
  EventChunk e;
  e.reserve(n);
  std::int64_t t = t0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t r = rng.next_u64();
    t += (r & 0xff) < 77 ? 1 : 0;
    e.t_us.push_back(t);
    e.x.push_back(static_cast<std::uint16_t>(((r >> 8) & 0xffff) % static_cast<std::uint64_t>(s.width_px)));
    e.y.push_back(static_cast<std::uint16_t>(((r >> 24) & 0xffff) % static_cast<std::uint64_t>(s.height_px)));
    e.polarity.push_back((r >> 40) & 1 ? std::int8_t{1} : std::int8_t{-1});
  }
  return e;
}

fs::path mvsec_file(std::size_t n) { return g_dir / ("bench" + std::to_string(n) + "_data.hdf5"); }
fs::path dsec_file(std::size_t n, const char* side) {
  return g_dir / ("dsec" + std::to_string(n) + "_" + side + ".h5");
}

void write_files(std::size_t n) {
  const auto l = random_events(1, n, 1'504'645'177'500'000, io::kMvsecSensor);
  const auto r = random_events(2, n, 1'504'645'177'500'100, io::kMvsecSensor);
  test::h5::write_mvsec_data(mvsec_file(n), test::h5::mvsec_rows(l), test::h5::mvsec_rows(r));
  test::h5::DsecLayout layout;
  layout.t_offset_us = 36'470'000'000;
  layout.chunk_rows = 1 << 16;  // hdf5plugin-style chunking; DSEC's own chunk size is not published
  const auto dl = random_events(3, n, 36'470'000'000, io::kDsecSensor);
  const auto dr = random_events(4, n, 36'470'000'050, io::kDsecSensor);
  test::h5::write_dsec_events(dsec_file(n, "left"), dl, layout);
  test::h5::write_dsec_events(dsec_file(n, "right"), dr, layout);
}

std::unique_ptr<io::StereoEventSource> open(bool dsec, std::size_t n) {
  if (dsec) {
    io::DsecEventsOptions o;
    o.left_file = dsec_file(n, "left");
    o.right_file = dsec_file(n, "right");
    return io::open_dsec_events(o);
  }
  io::MvsecEventsOptions o;
  o.file = mvsec_file(n);
  return io::open_mvsec_events(o);
}

// Reads the whole sequence in windows of chunk_us; returns the number of events.
std::uint64_t read_all(io::StereoEventSource& src, std::int64_t chunk_us) {
  io::ChunkCursor cursor(src, chunk_us, src.info().span);
  StereoEventChunk c;
  std::uint64_t n = 0;
  while (cursor.next(&c)) n += c.left.size() + c.right.size();
  return n;
}

void BM_Read(benchmark::State& state, bool dsec) {
  const auto chunk_us = state.range(0);
  std::uint64_t events = 0;
  for (auto _ : state) {
    auto src = open(dsec, g_events);
    events += read_all(*src, chunk_us);
  }
  state.counters["events_per_s"] = benchmark::Counter(static_cast<double>(events), benchmark::Counter::kIsRate);
}

// Peak RSS (KiB) of this process's address space: VmHWM of /proc/self/status (reset by exec, unlike
// ru_maxrss, which keeps the pre-exec peak of a forked child).
long peak_rss_kib() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return -1;
  char line[256];
  long kib = -1;
  while (std::fgets(line, sizeof line, f)) {
    if (std::strncmp(line, "VmHWM:", 6) == 0) kib = std::strtol(line + 6, nullptr, 10);
  }
  std::fclose(f);
  return kib;
}

// Peak RSS (KiB) of a fresh process (this program re-executed) that fully reads the files of length n.
long child_peak_rss_kib(bool dsec, std::size_t n) {
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const std::string cmd =
      "'" + self + "' --rss_child=" + (dsec ? "1:" : "0:") + std::to_string(n) + " '--rss_dir=" + g_dir.string() + "'";
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  long kib = -1;
  if (std::fscanf(p, "%ld", &kib) != 1) kib = -1;
  return pclose(p) == 0 ? kib : -1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strncmp(argv[1], "--rss_child=", 12) == 0 && std::strncmp(argv[2], "--rss_dir=", 10) == 0) {
    g_dir = argv[2] + 10;
    const bool dsec = argv[1][12] == '1';
    const std::size_t n = std::stoul(argv[1] + 14);
    auto src = open(dsec, n);
    const bool ok = read_all(*src, 50'000) == 2 * n;
    std::printf("%ld\n", peak_rss_kib());
    return ok ? 0 : 1;
  }
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--events_per_camera=", 20) == 0) {
      g_events = std::stoul(argv[i] + 20);
      argv[i][0] = '\0';
    }
  }
  const char* tmp = std::getenv("TMPDIR");
  g_dir = fs::path(tmp ? tmp : "/tmp") / ("esvo_io_read_bench_" + std::to_string(::getpid()));
  fs::create_directories(g_dir);
  const std::size_t small = g_events / 10;
  std::fprintf(stderr, "writing %zu and %zu events per camera (MVSEC + DSEC Blosc=%d) to %s ...\n", small, g_events,
               test::h5::blosc_available() ? 1 : 0, g_dir.c_str());
  write_files(small);
  write_files(g_events);
  std::fprintf(stderr, "file sizes: MVSEC %.1f MB, DSEC left %.1f MB for %zu events per camera\n",
               static_cast<double>(fs::file_size(mvsec_file(g_events))) / 1e6,
               static_cast<double>(fs::file_size(dsec_file(g_events, "left"))) / 1e6, g_events);

  benchmark::RegisterBenchmark("mvsec_read", BM_Read, false)->Arg(1000)->Arg(50'000)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("dsec_blosc_read", BM_Read, true)->Arg(1000)->Arg(50'000)->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  for (bool dsec : {false, true}) {
    const long a = child_peak_rss_kib(dsec, small);
    const long b = child_peak_rss_kib(dsec, g_events);
    std::printf("%s peak RSS of a full read: %zu ev/cam %ld KiB, %zu ev/cam %ld KiB (ratio %.3f)\n",
                dsec ? "dsec " : "mvsec", small, a, g_events, b, a > 0 ? static_cast<double>(b) / a : 0.0);
  }
  benchmark::Shutdown();
  fs::remove_all(g_dir);
  return 0;
}
