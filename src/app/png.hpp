#pragma once
// A minimal PNG encoder for the debug frames: 8-bit RGB, one zlib stream, no interlacing. Our own
// (zlib's deflate and CRC-32) rather than OpenCV's imgcodecs, whose dependencies (GDAL and ~120 more
// shared libraries) cost every esvo-cli process 0.13 s of start-up, about a tenth of a 20 s
// MVSEC-like run, whether it writes a picture or not.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace esvo::app {

// The PNG file of a width x height image of 3 bytes per pixel in B, G, R order (OpenCV's CV_8UC3),
// rows `stride` bytes apart. Throws esvo::Error if zlib fails or the image is empty.
[[nodiscard]] std::vector<unsigned char> encode_png_bgr(const std::uint8_t* bgr, int width, int height,
                                                        std::size_t stride);

}  // namespace esvo::app
