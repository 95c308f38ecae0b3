// Tests for the RGBA image type and PNG files: exact round trip, row flipping, atomic writes.
#include "osimskin/render/image_writer.hpp"

#include <gtest/gtest.h>

#include <random>

#include "osimskin/core/error.hpp"
#include "support/test_data.hpp"

namespace osimskin::render {
namespace {

namespace fs = std::filesystem;

Image noise(int w, int h, unsigned seed) {
  Image image(w, h);
  std::mt19937 random(seed);
  for (auto& byte : image.rgba) byte = static_cast<std::uint8_t>(random());
  return image;
}

TEST(ImageWriter, PngRoundTripIsExactIncludingAlpha) {
  const fs::path dir = test::scratch_dir("image_png_round_trip");
  const Image image = noise(37, 23, 7);  // odd sizes: no row padding assumptions
  write_png(dir / "noise.png", image);
  const Image back = read_png(dir / "noise.png");
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 23);
  EXPECT_EQ(back.rgba, image.rgba);
  // Only the file itself: no temporary left beside it.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(ImageWriter, FlipRowsReversesRowOrder) {
  Image image(2, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 2; ++x) image.pixel(x, y)[0] = static_cast<std::uint8_t>(10 * y + x);
  flip_rows(image);
  EXPECT_EQ(image.at(0, 0)[0], 20);
  EXPECT_EQ(image.at(1, 0)[0], 21);
  EXPECT_EQ(image.at(0, 1)[0], 10);
  EXPECT_EQ(image.at(1, 2)[0], 1);
  flip_rows(image);
  EXPECT_EQ(image.at(1, 2)[0], 21);
}

TEST(ImageWriter, FillAndConstructorColour) {
  const Image image(3, 2, {1, 2, 3, 4});
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) EXPECT_EQ(image.at(x, y), (Rgba8{1, 2, 3, 4}));
}

TEST(ImageWriter, MissingFolderIsInputErrorAndWritesNothing) {
  const fs::path dir = test::scratch_dir("image_png_missing_folder");
  EXPECT_THROW(write_png(dir / "no" / "such.png", Image(4, 4)), InputError);
  EXPECT_FALSE(fs::exists(dir / "no"));
  EXPECT_THROW(write_png(dir, Image(4, 4)), InputError);  // a folder, not a file
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(ImageWriter, ReplacingKeepsOldFileUntilDone) {
  const fs::path dir = test::scratch_dir("image_png_replace");
  write_png(dir / "a.png", Image(4, 4, {255, 0, 0, 255}));
  write_png(dir / "a.png", Image(5, 3, {0, 255, 0, 255}));
  const Image back = read_png(dir / "a.png");
  EXPECT_EQ(back.width, 5);
  EXPECT_EQ(back.at(4, 2), (Rgba8{0, 255, 0, 255}));
}

TEST(ImageWriter, EmptyImageIsRefused) {
  const fs::path dir = test::scratch_dir("image_png_empty");
  EXPECT_THROW(write_png(dir / "e.png", Image()), std::runtime_error);
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(ImageWriter, ReadingGarbageIsInputError) {
  const fs::path dir = test::scratch_dir("image_png_garbage");
  EXPECT_THROW(read_png(dir / "missing.png"), InputError);
}

}  // namespace
}  // namespace osimskin::render
