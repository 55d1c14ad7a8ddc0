#include "rescuemap/io/png_image.hpp"

#include <png.h>
#include <unistd.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <system_error>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/io_error.hpp"

namespace rescuemap {

namespace {
constexpr int kMaxSide = 32768;
}  // namespace

RgbImage::RgbImage(int w, int h, Rgb fill) : width(w), height(h) {
  if (w < 1 || h < 1 || w > kMaxSide || h > kMaxSide)
    throw InvalidArgument("image size " + std::to_string(w) + " x " + std::to_string(h) +
                          " is out of range [1, " + std::to_string(kMaxSide) + "] per side");
  pixels.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3);
  for (std::size_t i = 0; i < pixels.size(); i += 3) {
    pixels[i] = fill.r;
    pixels[i + 1] = fill.g;
    pixels[i + 2] = fill.b;
  }
}

Rgb RgbImage::at(int x, int y) const {
  if (!contains(x, y))
    throw InvalidArgument("pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") is outside the " +
                          std::to_string(width) + " x " + std::to_string(height) + " image");
  const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3;
  return {pixels[i], pixels[i + 1], pixels[i + 2]};
}

void RgbImage::set(int x, int y, Rgb c) {
  if (!contains(x, y)) return;
  const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3;
  pixels[i] = c.r;
  pixels[i + 1] = c.g;
  pixels[i + 2] = c.b;
}

void write_png(const std::filesystem::path& path, const RgbImage& image) {
  if (image.width < 1 || image.height < 1 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3)
    throw InvalidArgument("write_png: " + path.string() + ": image is empty or its pixel buffer has the wrong size");
  // Temporary name unique per process, in the same directory so rename() is atomic.
  std::filesystem::path tmp = path;
  tmp += ".tmp" + std::to_string(::getpid());

  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  const int ok = png_image_write_to_file(&png, tmp.c_str(), 0, image.pixels.data(), image.width * 3, nullptr);
  if (!ok) {
    const std::string why = png.message;
    png_image_free(&png);
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw IoError(path.string() + ": cannot write PNG: " + why);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw IoError(path.string() + ": cannot rename the temporary PNG into place: " + ec.message());
  }
}

RgbImage read_png(const std::filesystem::path& path) {
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) {
    const std::string why = png.message;
    png_image_free(&png);
    throw ParseError(path.string(), ParseError::Where::kNone, 0, "not a readable PNG: " + why);
  }
  png.format = PNG_FORMAT_RGB;
  if (png.width < 1 || png.height < 1 || png.width > kMaxSide || png.height > kMaxSide) {
    png_image_free(&png);
    throw ParseError(path.string(), ParseError::Where::kNone, 0, "PNG size out of range");
  }
  RgbImage image(static_cast<int>(png.width), static_cast<int>(png.height), Rgb{});
  if (!png_image_finish_read(&png, nullptr, image.pixels.data(), image.width * 3, nullptr)) {
    const std::string why = png.message;
    png_image_free(&png);
    throw ParseError(path.string(), ParseError::Where::kNone, 0, "corrupt PNG: " + why);
  }
  return image;
}

}  // namespace rescuemap
