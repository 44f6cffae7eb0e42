// render/inputs and the image/text/GIF helpers (no GL): bad motion files and sizes give errors that
// name the file or the option; then joints, features and BVH of the shared data load alike.
#include <cmath>
#include <filesystem>
#include <functional>
#include <string>

#include <gif_lib.h>
#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "expect_error.h"
#include <unistd.h>

#include "render/gif.h"
#include "render/image.h"
#include "render/inputs.h"
#include "render/text.h"
#include "shared_data.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace fs = std::filesystem;
using namespace t2m;
using namespace t2m::render;

namespace {

class RenderInputs : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("t2m_render_inputs_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

void expect_error(const std::function<void()>& fn, const std::string& names, const std::string& problem) {
  t2m::test::expect_error_with(fn, {names, problem});
}

}  // namespace

TEST_F(RenderInputs, BadMotionFilesAreClearErrors) {
  const fs::path missing = dir_ / "missing.npy";
  expect_error([&] { load_motion_file(missing); }, missing.string(), "no such file");
  expect_error([&] { load_motion_file(dir_); }, dir_.string(), "folder");
  const fs::path txt = dir_ / "motion.txt";
  write_file_atomic(txt, "hello");
  expect_error([&] { load_motion_file(txt); }, txt.string(), "unknown motion file type");
  // A motion with 0 frames (a valid .npy of shape (0, 22, 3)).
  const fs::path empty = dir_ / "empty.npy";
  write_npy(empty, static_cast<const float*>(nullptr), {0, 22, 3});
  expect_error([&] { load_motion_file(empty); }, empty.string(), "");
  // Wrong joint count, wrong feature width, 1-D.
  std::vector<float> data(2 * 7 * 3, 0.0f);
  const fs::path seven = dir_ / "seven.npy";
  write_npy(seven, data.data(), {2, 7, 3});
  EXPECT_THROW(load_motion_file(seven), Error);
  const fs::path width = dir_ / "width.npy";
  write_npy(width, data.data(), {2, 21});
  EXPECT_THROW(load_motion_file(width), Error);
  const fs::path flat = dir_ / "flat.npy";
  write_npy(flat, data.data(), {42});
  expect_error([&] { load_motion_file(flat); }, flat.string(), "1-d array is neither features");
  const fs::path bvh = dir_ / "broken.bvh";
  write_file_atomic(bvh, "HIERARCHY\nROOT Hips\n{\n");
  expect_error([&] { load_motion_file(bvh); }, bvh.string(), "");
}

TEST_F(RenderInputs, EmptyMotionSaysSo) {
  const fs::path empty = dir_ / "empty.npy";
  write_npy(empty, static_cast<const float*>(nullptr), {0, 22, 3});
  try {
    load_motion_file(empty);
    FAIL();
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("empty.npy"), std::string::npos) << msg;
    EXPECT_TRUE(msg.find("frame") != std::string::npos || msg.find("empty") != std::string::npos) << msg;
  }
}

TEST(RenderInputsSize, ParseSize) {
  for (const char* bad : {"0x0", "0x10", "10x0", "x", "", "10", "10x", "x10", "-5x5", "5x-5", "axb", "10x10x10",
                          "99999x1", "8193x8193", "1e3x10"})
    expect_error([&] { parse_size(bad); }, "--size", "");
  EXPECT_EQ(parse_size("640x480"), glm::ivec2(640, 480));
  EXPECT_EQ(parse_size("1X1"), glm::ivec2(1, 1));
  EXPECT_EQ(parse_size("8192x8192"), glm::ivec2(8192, 8192));
}

TEST_F(RenderInputs, JointsFeaturesAndBvhLoadOnTheFloor) {
  const std::string joints = "data/humanml3d/new_joints/012314.npy";
  const std::string feats = "data/humanml3d/new_joint_vecs/012314.npy";
  T2M_REQUIRE_SHARED(joints);
  T2M_REQUIRE_SHARED(feats);
  const LoadedMotion j = load_motion_file(test::shared_path(joints));
  const LoadedMotion f = load_motion_file(test::shared_path(feats));
  EXPECT_EQ(j.kind, "joints");
  EXPECT_EQ(f.kind, "features");
  EXPECT_EQ(j.label, "012314");
  ASSERT_EQ(j.joints.num_frames, 170);
  ASSERT_EQ(f.joints.num_frames, 170);
  EXPECT_EQ(f.contacts.size(), 170u);
  EXPECT_TRUE(j.contacts.empty());
  float max_diff = 0.0f, lowest = 1e9f;
  for (std::size_t i = 0; i < j.joints.positions.size(); ++i) {
    max_diff = std::max(max_diff, glm::length(j.joints.positions[i] - f.joints.positions[i]));
    lowest = std::min(lowest, j.joints.positions[i].y);
  }
  EXPECT_LT(max_diff, 1e-5f);  // recover_from_ric reproduces new_joints
  EXPECT_NEAR(lowest, 0.0f, 1e-6f);
  const std::string bvh = "/usr/share/assimp/models/BVH/01_01.bvh";
  if (!fs::exists(bvh)) GTEST_SKIP() << "assimp-testmodels absent";
  const LoadedMotion b = load_motion_file(bvh);
  EXPECT_EQ(b.skeleton, &t2m_skeleton());
  EXPECT_NE(b.kind.find("bvh"), std::string::npos);
  EXPECT_FLOAT_EQ(b.joints.fps, 20.0f);
  float top = 0.0f;
  for (const auto& p : b.joints.positions) top = std::max(top, p.y);
  EXPECT_GT(top, 1.3f);  // a person in metres
  EXPECT_LT(top, 2.3f);
}

TEST(RenderImage, DownsampleBlendPasteAndPngRoundTrip) {
  Image a(4, 2, {0, 0, 0, 255});
  a.set(0, 0, {255, 255, 255, 255});
  const Image d = downsample(a, 2);
  ASSERT_EQ(d.width, 2);
  EXPECT_EQ(d.at(0, 0).r, 64);  // one white pixel of four
  EXPECT_THROW(downsample(Image(3, 3), 2), Error);
  Image b(2, 2, {0, 0, 0, 255});
  b.blend(0, 0, {200, 100, 0, 255}, 0.5f);
  EXPECT_EQ(b.at(0, 0).r, 100);
  b.blend(5, 5, {255, 255, 255, 255}, 1.0f);  // outside: ignored
  Image big(4, 4);
  big.paste(b, 3, 3);  // clipped
  EXPECT_EQ(big.at(3, 3).r, 100);
  EXPECT_THROW(encode_png(Image()), Error);
  const fs::path p = fs::temp_directory_path() / ("t2m_png_" + std::to_string(::getpid()) + ".png");
  write_png(p, a);
  const Image back = read_png(p);
  fs::remove(p);
  EXPECT_EQ(back.pixels, a.pixels);
  EXPECT_THROW(write_png("/nonexistent-folder/x.png", a), Error);
  EXPECT_THROW(read_png("/nonexistent-folder/x.png"), Error);
}

TEST(RenderText, FontMeasuresWrapsAndDraws) {
  EXPECT_THROW(Font("/nonexistent/font.ttf"), Error);
  const Font font = Font::load_default();
  EXPECT_GT(font.measure("Hello", 16.0f), 20.0f);
  EXPECT_GT(font.measure("Hello world", 16.0f), font.measure("Hello", 16.0f));
  EXPECT_EQ(font.measure("", 16.0f), 0.0f);
  const auto lines = font.wrap("a person walks forward and turns around", 16.0f, 120.0f);
  ASSERT_GE(lines.size(), 2u);
  for (const auto& l : lines) EXPECT_LE(font.measure(l, 16.0f), 120.0f + font.measure("around", 16.0f));
  const std::string elided = font.elide("a very long caption that will not fit", 16.0f, 80.0f);
  EXPECT_LE(font.measure(elided, 16.0f), 80.0f);
  EXPECT_NE(elided.find("\xE2\x80\xA6"), std::string::npos);
  Image im(120, 30, {255, 255, 255, 255});
  font.draw(im, "Tennis \xC3\xA9", 2.0f, 2.0f, 18.0f, {0, 0, 0, 255});
  int ink = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 120; ++x) ink += im.at(x, y).r < 128;
  EXPECT_GT(ink, 40);
  EXPECT_EQ(decode_utf8("a\xC3\xA9\xE2\x80\xA6"), (std::vector<char32_t>{U'a', 0xE9, 0x2026}));
  EXPECT_EQ(decode_utf8("\xFF"), std::vector<char32_t>{0xFFFD});
  EXPECT_EQ(decode_utf8("\xC3"), std::vector<char32_t>{0xFFFD});  // truncated sequence
}

TEST(RenderGif, EncodesFramesWithOnePaletteAndTheDelay) {
  EXPECT_THROW(encode_gif({}, 20.0f), Error);
  EXPECT_THROW(encode_gif({Image(4, 4)}, 0.0f), Error);
  EXPECT_THROW(encode_gif({Image(4, 4), Image(5, 4)}, 20.0f), Error);
  std::vector<Image> frames;
  for (int i = 0; i < 7; ++i) {
    Image f(32, 16, {240, 240, 235, 255});
    f.fill_rect(i * 4, 4, 6, 8, {220, 80, 60, 255});  // a red block moving right
    frames.push_back(f);
  }
  const fs::path p = fs::temp_directory_path() / ("t2m_gif_" + std::to_string(::getpid()) + ".gif");
  write_gif(p, frames, 12.5f);
  int err = 0;
  GifFileType* gif = DGifOpenFileName(p.c_str(), &err);
  ASSERT_NE(gif, nullptr);
  ASSERT_EQ(DGifSlurp(gif), GIF_OK);
  EXPECT_EQ(gif->ImageCount, 7);
  GraphicsControlBlock gcb;
  ASSERT_EQ(DGifSavedExtensionToGCB(gif, 3, &gcb), GIF_OK);
  EXPECT_EQ(gcb.DelayTime, 8);  // 12.5 fps (KIT) = 8/100 s
  // The red block's pixels decode to (nearly) red in frame 3.
  const ColorMapObject* map = gif->SColorMap;
  ASSERT_NE(map, nullptr);
  // Frame 3 stores only the rectangle that changed since frame 2; (13, 8) lies inside it.
  const GifImageDesc& desc = gif->SavedImages[3].ImageDesc;
  ASSERT_TRUE(desc.Left <= 13 && 13 < desc.Left + desc.Width && desc.Top <= 8 && 8 < desc.Top + desc.Height);
  EXPECT_LT(desc.Width, 32);
  const GifByteType idx = gif->SavedImages[3].RasterBits[(8 - desc.Top) * desc.Width + (13 - desc.Left)];
  EXPECT_NEAR(map->Colors[idx].Red, 220, 8);
  EXPECT_NEAR(map->Colors[idx].Green, 80, 8);
  DGifCloseFile(gif, &err);
  fs::remove(p);
}

TEST(RenderGif, UnchangedPixelsAreNotStoredAgain) {
  // A still image repeated: later frames shrink to a pixel, yet decode to the whole picture.
  std::vector<Image> still(5, Image(40, 30, {30, 120, 200, 255}));
  const std::string one = encode_gif({still[0]}, 20.0f), five = encode_gif(still, 20.0f);
  EXPECT_LT(five.size(), one.size() + 4 * 40);
  const fs::path p = fs::temp_directory_path() / ("t2m_gif_still_" + std::to_string(::getpid()) + ".gif");
  write_file_atomic(p, five);
  int err = 0;
  GifFileType* gif = DGifOpenFileName(p.c_str(), &err);
  ASSERT_NE(gif, nullptr);
  ASSERT_EQ(DGifSlurp(gif), GIF_OK);
  EXPECT_EQ(gif->ImageCount, 5);
  EXPECT_EQ(gif->SavedImages[0].ImageDesc.Width, 40);
  EXPECT_EQ(gif->SavedImages[4].ImageDesc.Width, 1);
  DGifCloseFile(gif, &err);
  fs::remove(p);
}
