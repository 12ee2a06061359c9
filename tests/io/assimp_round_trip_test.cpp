// FBX and glTF through assimp: a real CMU BVH (bvh-daz/02/02_01.bvh, its first 200
// frames) written by write_motion (assimp's "fbxa", "gltf2", "glb2" exporters) and read
// back by read_motion gives the BVH's joint world positions within 1 mm on every
// frame. Hand-made files, units, axes and bad input: assimp_reader_test.cpp.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fmt/format.h>

#include <filesystem>
#include <string>
#include <vector>

#include "io/assimp_reader.hpp"
#include "io/motion_file.hpp"
#include "io/motion_writer.hpp"
#include "skeleton/kinematics.hpp"
#include "support/data.hpp"
#include "support/joint_distance.hpp"

namespace ps {
namespace {

namespace fs = std::filesystem;

// A fresh folder per format.
fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("ps_assimp_rt_{}_{}", ::getpid(), name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir / name;
}

class AssimpRoundTrip : public ::testing::TestWithParam<MotionFormat> {};

TEST_P(AssimpRoundTrip, CmuBvhReadsBackWithinOneMillimetre) {
  const fs::path source = test::cmu("bvh-daz/02/02_01.bvh");
  if (!fs::exists(source)) GTEST_SKIP() << "no CMU data at " << source;
  auto full = read_motion(source);
  ASSERT_TRUE(full) << full.error().describe();
  auto clip = slice(*full, 0, std::min(200, full->frames));
  ASSERT_TRUE(clip) << clip.error().describe();

  const MotionFormat format = GetParam();
  const fs::path out = scratch(fmt::format("02_01{}", format_extension(format)));
  ASSERT_TRUE(write_motion(*clip, out, format)) << format_name(format);
  for (const fs::path& file : written_files(out, format)) EXPECT_TRUE(fs::exists(file)) << file;
  // Nothing but the written files is left beside them (the temporary folder is gone).
  EXPECT_EQ(std::distance(fs::directory_iterator(out.parent_path()), fs::directory_iterator()),
            static_cast<long>(written_files(out, format).size()));

  auto again = read_motion(out);
  ASSERT_TRUE(again) << again.error().describe();
  EXPECT_EQ(again->format, format == MotionFormat::fbx ? "fbx" : "gltf");
  ASSERT_EQ(again->frames, clip->frames);
  EXPECT_NEAR(again->fps, clip->fps, 1e-3 * clip->fps);  // snapped to a whole fps
  EXPECT_EQ(again->joint_count(), clip->joint_count());
  EXPECT_EQ(again->skeleton->joint_name(0), clip->skeleton->joint_name(0));
  EXPECT_LT(test::max_joint_distance_m(*clip, *again), 1e-3);
  if (!HasFailure()) fs::remove_all(out.parent_path());  // kept to look at
}

INSTANTIATE_TEST_SUITE_P(Formats, AssimpRoundTrip,
                         ::testing::Values(MotionFormat::fbx, MotionFormat::gltf, MotionFormat::glb),
                         [](const auto& param) { return std::string(format_name(param.param)); });

}  // namespace
}  // namespace ps
