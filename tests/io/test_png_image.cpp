#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/io_error.hpp"
#include "rescuemap/io/png_image.hpp"

#include "io_test_util.hpp"

namespace rescuemap {
namespace {

using ::rescuemap::testing::TempDir;  // tests/io/io_test_util.hpp

RgbImage random_image(int w, int h, unsigned seed) {
  RgbImage img(w, h, Rgb{});
  std::mt19937 rng(seed);
  for (auto& b : img.pixels) b = static_cast<std::uint8_t>(rng() & 0xFF);
  return img;
}

TEST(PngImage, RoundTripIsExact) {
  TempDir dir;
  const RgbImage img = random_image(37, 21, 1);
  write_png(dir / "a.png", img);
  const RgbImage back = read_png(dir / "a.png");
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 21);
  EXPECT_EQ(back.pixels, img.pixels);
  // PNG signature on disk.
  std::ifstream in(dir / "a.png", std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
}

TEST(PngImage, PixelAccessAndClipping) {
  RgbImage img(4, 3, Rgb{10, 20, 30});
  EXPECT_EQ(img.at(3, 2), (Rgb{10, 20, 30}));
  img.set(1, 2, Rgb{1, 2, 3});
  EXPECT_EQ(img.at(1, 2), (Rgb{1, 2, 3}));
  img.set(-1, 0, Rgb{9, 9, 9});  // clipped, no effect
  img.set(4, 0, Rgb{9, 9, 9});
  EXPECT_EQ(img.at(0, 0), (Rgb{10, 20, 30}));
  EXPECT_THROW(img.at(4, 0), InvalidArgument);
  EXPECT_THROW(RgbImage(0, 5, Rgb{}), InvalidArgument);
  EXPECT_THROW(RgbImage(5, 40000, Rgb{}), InvalidArgument);
}

TEST(PngImage, FailedWriteLeavesExistingFileIntactAndNoTemporary) {
  TempDir dir;
  const RgbImage first = random_image(8, 8, 2);
  write_png(dir / "keep.png", first);
  RgbImage broken = random_image(8, 8, 3);
  broken.pixels.resize(10);  // inconsistent buffer: refused before anything is written
  EXPECT_THROW(write_png(dir / "keep.png", broken), InvalidArgument);
  EXPECT_EQ(read_png(dir / "keep.png").pixels, first.pixels);
  // A directory that does not exist: IoError naming the file.
  try {
    write_png(dir / "missing" / "x.png", first);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("x.png"), std::string::npos);
  }
  // Overwriting works and leaves only the target behind.
  const RgbImage second = random_image(8, 8, 4);
  write_png(dir / "keep.png", second);
  EXPECT_EQ(read_png(dir / "keep.png").pixels, second.pixels);
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST(PngImage, ReadingGarbageIsAParseErrorNamingTheFile) {
  TempDir dir;
  std::ofstream(dir / "bad.png") << "this is not a png";
  try {
    read_png(dir / "bad.png");
    FAIL() << "expected ParseError";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.png"), std::string::npos);
  }
  EXPECT_THROW(read_png(dir / "absent.png"), ParseError);
  // A truncated PNG.
  write_png(dir / "full.png", random_image(64, 64, 5));
  const auto size = std::filesystem::file_size(dir / "full.png");
  std::filesystem::copy_file(dir / "full.png", dir / "cut.png");
  std::filesystem::resize_file(dir / "cut.png", size / 2);
  EXPECT_THROW(read_png(dir / "cut.png"), ParseError);
}

}  // namespace
}  // namespace rescuemap
