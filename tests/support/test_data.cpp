#include "support/test_data.hpp"

#include <fmt/format.h>
#include <unistd.h>
#include <zlib.h>

#include <atomic>
#include <fstream>
#include <stdexcept>
#include <system_error>

#ifndef ESVO_TEST_DATA_DIR  // benchmarks may leave it out
#define ESVO_TEST_DATA_DIR "esvo_testdata"
#endif

namespace esvo::test {
namespace fs = std::filesystem;

namespace {

const fs::path& source_root() {
  static const fs::path kRoot = fs::path(ESVO_TEST_SOURCE_DATA_DIR);
  return kRoot;
}

bool is_gz(const fs::path& p) { return p.extension() == ".gz"; }

void gunzip(const fs::path& from, const fs::path& to) {
  gzFile in = gzopen(from.c_str(), "rb");
  if (in == nullptr) throw std::runtime_error(fmt::format("{}: cannot open", from.string()));
  std::ofstream out(to, std::ios::binary);
  char buf[1 << 16];
  int n = 0;
  while ((n = gzread(in, buf, sizeof buf)) > 0) out.write(buf, n);
  const bool failed = n < 0;
  gzclose(in);
  if (failed || !out) throw std::runtime_error(fmt::format("{}: cannot unpack to {}", from.string(), to.string()));
}

// Copies `from` (a file or a folder) to `to`, unpacking every .gz file on the way (its name loses .gz).
void materialise(const fs::path& from, const fs::path& to) {
  if (fs::is_directory(from)) {
    fs::create_directories(to);
    for (const auto& e : fs::directory_iterator(from)) materialise(e.path(), to / e.path().filename());
    return;
  }
  fs::create_directories(to.parent_path());
  if (is_gz(from)) {
    gunzip(from, to.parent_path() / to.stem());
  } else {
    fs::copy_file(from, to);
  }
}

// The newest modification time under `p`: the cache key, so an edited data file is unpacked afresh.
std::int64_t newest_mtime(const fs::path& p) {
  auto stamp = [](const fs::path& f) {
    return static_cast<std::int64_t>(fs::last_write_time(f).time_since_epoch().count());
  };
  std::int64_t t = stamp(p);
  if (fs::is_directory(p)) {
    for (const auto& e : fs::recursive_directory_iterator(p)) t = std::max(t, stamp(e.path()));
  }
  return t;
}

bool holds_gz(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && is_gz(e.path())) return true;
  }
  return false;
}

// Unpacks `source` into the cache, in a folder keyed by its newest mtime (a file keeps its name inside
// it). The folder is built under a temporary name and renamed into place, so concurrent test
// processes never see half of it.
fs::path cached_copy(const fs::path& source, const std::string& relative) {
  const fs::path key = fs::path(ESVO_TEST_DATA_DIR) / "unpacked" / fmt::format("{}@{}", relative, newest_mtime(source));
  const bool folder = fs::is_directory(source);
  const fs::path result = folder ? key : key / fs::path(relative).filename();
  std::error_code ec;
  if (fs::exists(result, ec)) return result;
  static std::atomic<int> counter{0};
  const fs::path temp =
      fs::path(key).concat(fmt::format(".tmp.{}.{}", static_cast<long>(::getpid()), counter.fetch_add(1)));
  fs::remove_all(temp, ec);
  materialise(source, folder ? temp : temp / source.filename());
  fs::rename(temp, key, ec);
  if (ec) {
    // Another process won the race (the target exists and is not empty): use its copy.
    std::error_code ec2;
    fs::remove_all(temp, ec2);
    if (!fs::exists(result, ec2)) {
      throw std::runtime_error(
          fmt::format("{}: cannot move the unpacked copy into place ({})", key.string(), ec.message()));
    }
  }
  return result;
}

}  // namespace

fs::path data_path(const std::string& relative) {
  const fs::path plain = source_root() / relative;
  const fs::path packed = fs::path(plain).concat(".gz");
  if (fs::is_regular_file(plain)) return plain;
  if (fs::is_directory(plain)) return holds_gz(plain) ? cached_copy(plain, relative) : plain;
  if (fs::is_regular_file(packed)) return cached_copy(packed, relative);
  throw std::runtime_error(
      fmt::format("test data {} missing (neither {} nor {} exists)", relative, plain.string(), packed.string()));
}

}  // namespace esvo::test
