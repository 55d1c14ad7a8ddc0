#pragma once
// An 8-bit RGB raster and PNG files (libpng's simplified API, which reports
// errors as return codes instead of longjmp-ing through C++ frames).

#include <cstdint>
#include <filesystem>
#include <vector>

namespace rescuemap {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

// Row-major, top row first, 3 bytes per pixel.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;

  RgbImage() = default;
  // Throws InvalidArgument unless 1 <= width, height <= 32768.
  RgbImage(int width, int height, Rgb fill);

  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  Rgb at(int x, int y) const;               // unchecked beyond an assert-like bounds check (throws)
  void set(int x, int y, Rgb c);            // ignores pixels outside the image (clipping)
};

// Writes an 8-bit RGB PNG: to a temporary file beside `path`, then renamed over
// it, so a failed write leaves an existing file untouched. Throws
// IoError (io_error.hpp) naming the file on failure, InvalidArgument for an empty image.
void write_png(const std::filesystem::path& path, const RgbImage& image);

// Reads any PNG libpng can decode, converted to 8-bit RGB by libpng (grey
// expanded, alpha removed). Throws ParseError naming the file when it is missing
// or not a valid PNG.
RgbImage read_png(const std::filesystem::path& path);

}  // namespace rescuemap
