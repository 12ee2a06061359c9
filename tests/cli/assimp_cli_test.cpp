// FBX and glTF through the program: a folder mixing a CMU BVH (02_01, its first 200
// frames) and a glTF of the same clip imports in one go as two clips; `query --example`
// with the glTF ranks its own behaviour first; `export --format fbx|gltf|glb` writes
// files that read back with the behaviour's joint world positions within 1 mm.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "io/bvh.hpp"
#include "io/motion_file.hpp"
#include "io/motion_writer.hpp"
#include "skeleton/kinematics.hpp"
#include "support/joint_distance.hpp"

#include "cli/cli_with_index.hpp"

namespace ps::test {
namespace {

class AssimpCli : public CliWithIndex {
 protected:
  // <dir>/mixed/02_01.bvh and <dir>/mixed/walk.glb, the same 200 frames; false without data.
  bool stage_mixed_folder() {
    auto full = read_motion(cmu("bvh-daz/02/02_01.bvh"));
    if (!full) return false;
    auto clip = slice(*full, 0, std::min(200, full->frames));
    EXPECT_TRUE(clip);
    clip_ = std::move(*clip);
    fs::create_directories(dir_ / "mixed");
    EXPECT_TRUE(write_bvh(clip_, dir_ / "mixed" / "02_01.bvh"));
    EXPECT_TRUE(write_motion(clip_, dir_ / "mixed" / "walk.glb", MotionFormat::glb));
    return true;
  }
  Clip clip_;
};

TEST_F(AssimpCli, MixedFolderImportsAndGltfExampleFindsItself) {
  if (!stage_mixed_folder()) GTEST_SKIP() << "no CMU data";
  const std::string db = (dir_ / "mixed.db").string();
  const CliRun import = run("import --db " + db + " " + (dir_ / "mixed").string());
  ASSERT_EQ(import.status, 0) << import.err;
  const auto all = behaviors(db);
  std::vector<std::string> clips;
  for (const auto& b : all) clips.push_back(fs::path(b["clip"].get<std::string>()).filename().string());
  std::sort(clips.begin(), clips.end());
  clips.erase(std::unique(clips.begin(), clips.end()), clips.end());
  EXPECT_EQ(clips, (std::vector<std::string>{"02_01.bvh", "walk.glb"}));

  const fs::path glb = dir_ / "mixed" / "walk.glb";
  const CliRun query = run("query --json --top 3 --db " + db + " --example " + glb.string());
  ASSERT_EQ(query.status, 0) << query.err;
  const auto hits = nlohmann::json::parse(query.out);
  ASSERT_FALSE(hits.empty());
  EXPECT_EQ(hits[0]["clip"].get<std::string>(), glb.string()) << query.out;

  // `info` reads it too.
  const CliRun info = run("info --json " + glb.string());
  ASSERT_EQ(info.status, 0) << info.err;
  EXPECT_EQ(nlohmann::json::parse(info.out)["format"], "gltf");
}

TEST_F(AssimpCli, ExportFormatsReadBackWithinOneMillimetre) {
  if (!stage_mixed_folder()) GTEST_SKIP() << "no CMU data";
  fs::remove(dir_ / "mixed" / "walk.glb");
  const std::string db = (dir_ / "bvh.db").string();
  ASSERT_EQ(run("import -q --db " + db + " " + (dir_ / "mixed").string()).status, 0);
  const auto all = behaviors(db);
  ASSERT_FALSE(all.empty());
  const auto& b = all[0];
  const int start = b["start_frame"].get<int>();
  const int end = b["end_frame"].get<int>();
  auto expected = slice(clip_, start, end);
  ASSERT_TRUE(expected);
  const std::string id = std::to_string(b["id"].get<int>());
  for (const std::string format : {"fbx", "gltf", "glb", "bvh"}) {
    SCOPED_TRACE(format);
    const fs::path out = dir_ / ("out-" + format);
    const CliRun exported = run("export --db " + db + " " + id + " --format " + format + " -o " + out.string());
    ASSERT_EQ(exported.status, 0) << exported.err;
    const fs::path file = out / fmt::format("02_01_{}-{}.{}", start, end, format);
    ASSERT_TRUE(fs::exists(file)) << exported.out;
    if (format == "gltf") {
      EXPECT_TRUE(fs::exists(out / fmt::format("02_01_{}-{}.bin", start, end)));
    }
    auto back = read_motion(file);
    ASSERT_TRUE(back) << back.error().describe();
    EXPECT_EQ(back->frames, end - start);
    EXPECT_LT(test::max_joint_distance_m(*expected, *back), 1e-3);
    // Refused without --force, nothing written.
    const CliRun again = run("export --db " + db + " " + id + " --format " + format + " -o " + out.string());
    EXPECT_EQ(again.status, 2) << again.err;
  }
  EXPECT_EQ(run("export --db " + db + " " + id + " --format obj -o " + (dir_ / "x").string()).status, 2);
}

}  // namespace
}  // namespace ps::test
