#include "png.hpp"

#include <zlib.h>

#include <string>

#include "esvo/common/error.hpp"

namespace esvo::app {
namespace {

void put_u32(std::vector<unsigned char>* out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<unsigned char>(v >> shift));
}

// A chunk: length, type, data, CRC-32 of type and data (big-endian numbers).
void put_chunk(std::vector<unsigned char>* out, const char (&type)[5], const unsigned char* data, std::size_t n) {
  put_u32(out, static_cast<std::uint32_t>(n));
  const std::size_t start = out->size();
  out->insert(out->end(), type, type + 4);
  out->insert(out->end(), data, data + n);
  const uLong crc = crc32(0L, out->data() + start, static_cast<uInt>(4 + n));
  put_u32(out, static_cast<std::uint32_t>(crc));
}

}  // namespace

std::vector<unsigned char> encode_png_bgr(const std::uint8_t* bgr, int width, int height, std::size_t stride) {
  if (width <= 0 || height <= 0) {
    throw Error("PNG: empty image (" + std::to_string(width) + "x" + std::to_string(height) + ")");
  }
  // Scanlines: filter type 0 (none), then R, G, B per pixel.
  const auto w = static_cast<std::size_t>(width);
  std::vector<unsigned char> raw;
  raw.reserve(static_cast<std::size_t>(height) * (1 + 3 * w));
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* row = bgr + static_cast<std::size_t>(y) * stride;
    raw.push_back(0);
    for (std::size_t x = 0; x < w; ++x) {
      raw.push_back(row[3 * x + 2]);
      raw.push_back(row[3 * x + 1]);
      raw.push_back(row[3 * x]);
    }
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<unsigned char> packed(packed_size);
  if (compress2(packed.data(), &packed_size, raw.data(), static_cast<uLong>(raw.size()), Z_DEFAULT_COMPRESSION) !=
      Z_OK) {
    throw Error("PNG: zlib compression failed");
  }
  std::vector<unsigned char> out{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<unsigned char> ihdr;
  put_u32(&ihdr, static_cast<std::uint32_t>(width));
  put_u32(&ihdr, static_cast<std::uint32_t>(height));
  // 8 bits per sample, colour type 2 (RGB), compression 0 (deflate), filter method 0, no interlacing.
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});
  put_chunk(&out, "IHDR", ihdr.data(), ihdr.size());
  put_chunk(&out, "IDAT", packed.data(), packed_size);
  put_chunk(&out, "IEND", nullptr, 0);
  return out;
}

}  // namespace esvo::app
