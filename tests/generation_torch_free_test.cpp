// The generation pipeline built and linked without libtorch (t2m_infer alone): `t2m sample` and the
// viewer never load it. In this process no libtorch library is mapped, and the bundled model makes
// motions from text: sampled and given lengths, finite joints, the same motion again for a seed.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "model/bundle.h"
#include "model/generation.h"

namespace t2m {
namespace {

namespace fs = std::filesystem;

bool mapped(const std::string& library) {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line))
    if (line.find(library) != std::string::npos) return true;
  return false;
}

TEST(GenerationWithoutTorch, TheBundledModelMakesMotionsWithNoLibtorchLoaded) {
  if (!fs::exists("/proc/self/maps")) GTEST_SKIP() << "no /proc/self/maps";
  const fs::path dir = fs::path(T2M_SOURCE_DIR) / "assets" / "default";
  generation::PipelineOptions po;
  po.threads = 2;
  generation::Pipeline pipeline(bundle::load_bundle(dir), po);
  const std::vector<generation::TextInput> texts = {pipeline.encode_tokens(
      "a person walks forward", {"a/DET", "person/NOUN", "walk/VERB", "forward/ADV"})};
  auto item = [](std::uint64_t seed, std::optional<generation::LengthSpec> length) {
    generation::Item i;
    i.seed = seed;
    i.sample = 0;
    i.segments = {generation::Segment{0, length, "--length"}};
    return i;
  };
  const auto made = pipeline.generate(texts, {item(7, std::nullopt), item(7, generation::LengthSpec{60, false})}, {});
  ASSERT_EQ(made.size(), 2u);
  EXPECT_TRUE(made[0].segments[0].length_sampled);
  EXPECT_EQ(made[1].frames, 60);
  for (const auto& m : made) {
    ASSERT_GT(m.frames, 0);
    ASSERT_EQ(m.joints.positions.size(), static_cast<std::size_t>(m.frames) * 22);
    for (const auto& p : m.joints.positions) ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  }
  const auto again = pipeline.generate(texts, {item(7, std::nullopt)}, {});
  EXPECT_EQ(again[0].features.values, made[0].features.values);
  for (const char* library : {"libtorch", "libc10", "libgomp"}) EXPECT_FALSE(mapped(library)) << library << " is loaded";
}

}  // namespace
}  // namespace t2m
