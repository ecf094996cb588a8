#include "esvo/io/text_events.hpp"

#include <algorithm>
#include <charconv>
#include <string_view>

#include "esvo/common/error.hpp"
#include "esvo/common/time.hpp"
#include "esvo/io/atomic_file.hpp"

namespace esvo::io {
namespace {

[[noreturn]] void fail(const std::filesystem::path& path, std::size_t line, const std::string& what) {
  throw DataError(path.string() + ":" + std::to_string(line) + ": " + what +
                  " (expected `t x y p`: t seconds, x y integer pixels, p 0 or 1)");
}

bool is_space(char c) noexcept { return c == ' ' || c == '\t' || c == '\r' || c == ','; }

// Splits `line` into at most 5 whitespace-separated tokens; returns their number.
int tokenize(std::string_view line, std::string_view* tokens) {
  int n = 0;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    if (i >= line.size()) break;
    const std::size_t b = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (n == 5) return 6;
    tokens[n++] = line.substr(b, i - b);
  }
  return n;
}

bool parse_int(std::string_view s, long long* out) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::uint8_t count_decimals(std::string_view t) {
  const auto dot = t.find('.');
  if (dot == std::string_view::npos) return t.find_first_of("eE") == std::string_view::npos ? 0 : 9;
  std::size_t d = 0;
  for (std::size_t i = dot + 1; i < t.size() && t[i] >= '0' && t[i] <= '9'; ++i) ++d;
  if (t.find_first_of("eE") != std::string_view::npos) return 9;
  return static_cast<std::uint8_t>(std::min<std::size_t>(d, 9));
}

}  // namespace

std::string TextEvents::format_time(std::size_t i) const {
  const std::int64_t ns = t_ns[i];
  const int decimals = t_decimals[i];
  std::string out;
  // |ns| without overflow for INT64_MIN (not reachable from parse, but stay safe).
  const std::uint64_t mag = ns < 0 ? ~static_cast<std::uint64_t>(ns) + 1 : static_cast<std::uint64_t>(ns);
  if (ns < 0) out.push_back('-');
  out += std::to_string(mag / 1'000'000'000ULL);
  if (decimals > 0) {
    std::string frac = std::to_string(mag % 1'000'000'000ULL);
    frac.insert(0, 9 - frac.size(), '0');
    out.push_back('.');
    out.append(frac, 0, static_cast<std::size_t>(decimals));
  }
  return out;
}

EventChunk TextEvents::to_chunk_us() const {
  EventChunk c;
  c.reserve(size());
  for (std::size_t i = 0; i < size(); ++i) {
    const std::int64_t ns = t_ns[i];
    // round half away from zero
    const std::int64_t us = ns >= 0 ? (ns + 500) / 1000 : -((-ns + 500) / 1000);
    c.push_back(Event{us, x[i], y[i], polarity[i]});
  }
  return c;
}

TextEvents read_text_events(const std::filesystem::path& path, std::optional<SensorSize> sensor) {
  const std::string text = read_file(path);
  TextEvents ev;
  const std::size_t guess = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  ev.t_ns.reserve(guess);
  ev.x.reserve(guess);
  ev.y.reserve(guess);
  ev.polarity.reserve(guess);
  ev.t_decimals.reserve(guess);
  int max_x = -1;
  int max_y = -1;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  std::string_view all(text);
  while (pos < all.size()) {
    std::size_t end = all.find('\n', pos);
    if (end == std::string_view::npos) end = all.size();
    const std::string_view line = all.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    std::string_view tok[5];
    const int n = tokenize(line, tok);
    if (n == 0 || tok[0].front() == '#') continue;
    if (n != 4)
      fail(path, line_no, "expected 4 fields, found " + std::to_string(n > 5 ? 5 : n) + (n > 4 ? " or more" : ""));
    const auto t = parse_seconds_to_ns(tok[0]);
    if (!t) fail(path, line_no, "timestamp '" + std::string(tok[0]) + "' is not a decimal number of seconds");
    long long xv = 0, yv = 0, pv = 0;
    if (!parse_int(tok[1], &xv) || !parse_int(tok[2], &yv)) {
      fail(path, line_no, "pixel '" + std::string(tok[1]) + " " + std::string(tok[2]) + "' is not two integers");
    }
    if (xv < 0 || yv < 0 || xv > 65535 || yv > 65535) {
      fail(path, line_no, "pixel (" + std::to_string(xv) + ", " + std::to_string(yv) + ") out of range");
    }
    if (sensor && (xv >= sensor->width_px || yv >= sensor->height_px)) {
      fail(path, line_no,
           "pixel (" + std::to_string(xv) + ", " + std::to_string(yv) + ") lies outside the " +
               std::to_string(sensor->width_px) + "x" + std::to_string(sensor->height_px) + " sensor");
    }
    if (!parse_int(tok[3], &pv) || (pv != 0 && pv != 1)) {
      fail(path, line_no, "polarity '" + std::string(tok[3]) + "' is not 0 or 1");
    }
    if (!ev.t_ns.empty() && *t < ev.t_ns.back()) {
      fail(path, line_no, "timestamp " + std::string(tok[0]) + " s is earlier than the previous event's");
    }
    ev.t_ns.push_back(*t);
    ev.x.push_back(static_cast<std::uint16_t>(xv));
    ev.y.push_back(static_cast<std::uint16_t>(yv));
    ev.polarity.push_back(pv == 1 ? std::int8_t{1} : std::int8_t{-1});
    ev.t_decimals.push_back(count_decimals(tok[0]));
    max_x = std::max(max_x, static_cast<int>(xv));
    max_y = std::max(max_y, static_cast<int>(yv));
  }
  ev.extent = SensorSize{max_x + 1, max_y + 1};
  return ev;
}

std::unique_ptr<StereoEventSource> make_text_event_source(const std::filesystem::path& path,
                                                          std::optional<SensorSize> sensor) {
  const TextEvents ev = read_text_events(path, sensor);
  SequenceInfo info;
  info.sensor = sensor ? *sensor : ev.extent;
  info.description = "text:" + path.string();
  EventChunk left = ev.to_chunk_us();
  if (!left.empty()) {
    info.span = TimeWindow{left.t_us.front(), left.t_us.back() + 1};
    info.num_left = left.size();
  }
  return make_memory_source(std::move(info), std::move(left), EventChunk{});
}

}  // namespace esvo::io
