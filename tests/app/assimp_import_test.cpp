// Import of FBX and glTF beside BVH and AMC (CMU 02_01 in each form): one run takes
// the mixed folder, each rig becomes its own skeleton group (the FBX of the BVH's rig
// joins the BVH's group, a glTF of a 1.25x larger rig gets its own), and a glTF with
// two animations is indexed as two clips FILE#0 and FILE#1, replaced together when
// the file changes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <set>

#include <nlohmann/json.hpp>

#include "app/import.hpp"
#include "app/skeleton_groups.hpp"
#include "core/file.hpp"
#include "io/motion_file.hpp"
#include "io/motion_writer.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

namespace fs = std::filesystem;

class AssimpImport : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / fmt::format("ps_assimp_import_{}", ::getpid());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "mixed");
  }
  void TearDown() override { fs::remove_all(dir_); }

  Expected<ImportReport> import(const fs::path& input) {
    ImportSettings settings;
    settings.inputs = {input};
    settings.db = dir_ / "index.db";
    settings.jobs = 2;
    return run_import(settings, nullptr);
  }
  fs::path dir_;
};

// The same clip on a skeleton `factor` times as large.
Clip scaled(const Clip& clip, double factor) {
  RawSkeleton raw;
  raw.name = clip.skeleton->name() + "_large";
  for (int j = 0; j < clip.joint_count(); ++j) {
    raw.add(clip.skeleton->joint_name(j), clip.skeleton->parent(j), clip.skeleton->offset_m(j) * factor,
            clip.skeleton->is_end_site(j));
  }
  Clip out = clip;
  out.skeleton = std::make_shared<const Skeleton>(*Skeleton::build(raw));
  for (Vec3& t : out.translations) t *= factor;
  return out;
}

TEST_F(AssimpImport, MixedFolderGivesOneSkeletonGroupPerRig) {
  const fs::path bvh = test::cmu("bvh-daz/02/02_01.bvh");
  const fs::path amc = test::cmu("asf-amc/02/02_01.amc");
  if (!fs::exists(bvh) || !fs::exists(amc)) GTEST_SKIP() << "no CMU data";
  auto clip = read_motion(bvh);
  ASSERT_TRUE(clip) << clip.error().describe();
  fs::copy_file(bvh, dir_ / "mixed" / "02_01.bvh");
  fs::copy_file(amc, dir_ / "mixed" / "02_01.amc");
  fs::copy_file(test::cmu("asf-amc/02/02.asf"), dir_ / "mixed" / "02.asf");
  ASSERT_TRUE(write_motion(*clip, dir_ / "mixed" / "02_01_rig.fbx", MotionFormat::fbx));
  ASSERT_TRUE(write_motion(scaled(*clip, 1.25), dir_ / "mixed" / "02_01_large.gltf", MotionFormat::gltf));

  auto report = import(dir_ / "mixed");
  ASSERT_TRUE(report) << report.error().describe();
  EXPECT_EQ(report->files, 4);
  EXPECT_EQ(report->imported, 4);
  EXPECT_EQ(report->failed, 0) << (report->errors.empty() ? "" : report->errors[0].describe());

  auto index = Index::open(dir_ / "index.db", false);
  ASSERT_TRUE(index) << index.error().describe();
  auto clips = index->clips();
  ASSERT_TRUE(clips);
  std::set<std::string> formats;
  for (const auto& c : *clips) formats.insert(c.format);
  EXPECT_EQ(formats, (std::set<std::string>{"asf/amc", "bvh", "fbx", "gltf"}));
  auto skeletons = index->skeletons();
  ASSERT_TRUE(skeletons);
  auto grouping = group_skeletons(*skeletons, std::nullopt, kSkeletonGroupTolerance_m);
  ASSERT_TRUE(grouping) << grouping.error().describe();
  // CMU's ASF rig, the cgspeed BVH rig (with its FBX copy), the larger glTF rig.
  ASSERT_EQ(grouping->groups.size(), 3u);
  std::multiset<std::size_t> sizes;
  for (const auto& group : grouping->groups) sizes.insert(group.members.size());
  EXPECT_EQ(sizes, (std::multiset<std::size_t>{1, 1, 2}));
}

// Two glTF files of the same skeleton merged into one with both animations: the
// second file's buffer, views, accessors and animations appended to the first's.
void merge_gltf(const fs::path& into, const fs::path& from) {
  auto a = nlohmann::json::parse(*read_file(into));
  const auto b = nlohmann::json::parse(*read_file(from));
  const std::size_t buffers = a["buffers"].size();
  const std::size_t views = a["bufferViews"].size();
  const std::size_t accessors = a["accessors"].size();
  for (auto buffer : b["buffers"]) a["buffers"].push_back(buffer);
  for (auto view : b["bufferViews"]) {
    view["buffer"] = view["buffer"].get<std::size_t>() + buffers;
    a["bufferViews"].push_back(view);
  }
  for (auto accessor : b["accessors"]) {
    accessor["bufferView"] = accessor["bufferView"].get<std::size_t>() + views;
    a["accessors"].push_back(accessor);
  }
  for (auto animation : b["animations"]) {
    for (auto& sampler : animation["samplers"]) {
      sampler["input"] = sampler["input"].get<std::size_t>() + accessors;
      sampler["output"] = sampler["output"].get<std::size_t>() + accessors;
    }
    animation["name"] = "second";
    a["animations"].push_back(animation);
  }
  ASSERT_TRUE(write_file_atomic(into, a.dump()));
}

// mixed/both.gltf: 02_01's first 150 frames as animation 0, the rest as animation 1.
struct TwoAnimations {
  Clip clip, first;
  fs::path both;
};
TwoAnimations write_two_animations(const fs::path& dir) {
  TwoAnimations out;
  auto clip = read_motion(test::cmu("bvh-daz/02/02_01.bvh"));
  EXPECT_TRUE(clip) << clip.error().describe();
  if (!clip) return out;
  auto first = slice(*clip, 0, 150);
  auto second = slice(*clip, 150, clip->frames);
  EXPECT_TRUE(first && second);
  if (!first || !second) return out;
  out.both = dir / "mixed" / "both.gltf";
  EXPECT_TRUE(write_motion(*first, out.both, MotionFormat::gltf));
  EXPECT_TRUE(write_motion(*second, dir / "second.gltf", MotionFormat::gltf));
  fs::copy_file(dir / "second.bin", dir / "mixed" / "second.bin");
  merge_gltf(out.both, dir / "second.gltf");
  out.clip = std::move(*clip);
  out.first = std::move(*first);
  return out;
}

TEST_F(AssimpImport, SeveralAnimationsAreClipsOfTheirOwn) {
  if (!fs::exists(test::cmu("bvh-daz/02/02_01.bvh"))) GTEST_SKIP() << "no CMU data";
  const TwoAnimations made = write_two_animations(dir_);
  ASSERT_FALSE(made.both.empty());
  const Clip* clip = &made.clip;
  const Clip* first = &made.first;
  const fs::path& both = made.both;

  auto report = import(dir_ / "mixed");
  ASSERT_TRUE(report) << report.error().describe();
  ASSERT_EQ(report->failed, 0) << report->errors[0].describe();
  auto clips = [&] {
    auto index = Index::open(dir_ / "index.db", false);
    return index ? index->clips() : Expected<std::vector<ClipEntry>>(index.take_error());
  }();
  ASSERT_TRUE(clips) << clips.error().describe();
  ASSERT_EQ(clips->size(), 2u);
  EXPECT_EQ((*clips)[0].path, both.string() + "#0");
  EXPECT_EQ((*clips)[0].frames, 150);
  EXPECT_EQ((*clips)[1].path, both.string() + "#1");
  EXPECT_EQ((*clips)[1].frames, clip->frames - 150);
  EXPECT_EQ((*clips)[1].description, "second");  // the take's own name, with no description file
  // What the index stores reads back.
  auto again = read_motion((*clips)[1].path);
  ASSERT_TRUE(again) << again.error().describe();
  EXPECT_EQ(again->frames, clip->frames - 150);
  // Unchanged: skipped. One animation left: stored under the plain path, FILE#N gone.
  auto unchanged = import(dir_ / "mixed");
  ASSERT_TRUE(unchanged);
  EXPECT_EQ(unchanged->skipped, 1);
  ASSERT_TRUE(write_motion(*first, both, MotionFormat::gltf));
  ASSERT_TRUE(import(dir_ / "mixed"));
  auto reopened = Index::open(dir_ / "index.db", false);
  ASSERT_TRUE(reopened);
  auto now = reopened->clips();
  ASSERT_TRUE(now);
  ASSERT_EQ(now->size(), 1u);
  EXPECT_EQ((*now)[0].path, both.string());
}

// The animation chosen is part of what import compares: choosing another imports the
// file again (the same bytes, another clip), and choosing the same one again does not.
TEST_F(AssimpImport, ChoosingAnotherAnimationImportsAgain) {
  if (!fs::exists(test::cmu("bvh-daz/02/02_01.bvh"))) GTEST_SKIP() << "no CMU data";
  const TwoAnimations made = write_two_animations(dir_);
  ASSERT_FALSE(made.both.empty());
  auto import_animation = [&](const std::string& animation) {
    ImportSettings settings;
    settings.inputs = {made.both};
    settings.db = dir_ / "index.db";
    settings.read.animation = animation;
    return run_import(settings, nullptr);
  };
  auto stored_frames = [&] {
    auto index = Index::open(dir_ / "index.db", false);
    EXPECT_TRUE(index);
    auto clips = index ? index->clips() : Expected<std::vector<ClipEntry>>(index.take_error());
    EXPECT_TRUE(clips && clips->size() == 1u);
    return clips && clips->size() == 1u ? (*clips)[0].frames : -1;
  };
  auto run = import_animation("0");
  ASSERT_TRUE(run) << run.error().describe();
  EXPECT_EQ(run->imported, 1);
  EXPECT_EQ(stored_frames(), 150);
  run = import_animation("1");
  ASSERT_TRUE(run) << run.error().describe();
  EXPECT_EQ(run->imported, 1);
  EXPECT_EQ(stored_frames(), made.clip.frames - 150);
  run = import_animation("1");
  ASSERT_TRUE(run) << run.error().describe();
  EXPECT_EQ(run->skipped, 1);
  // The hash of the file alone is not that of the file with an animation chosen.
  ReadOptions plain, chosen;
  chosen.animation = "1";
  auto a = motion_file_hash(made.both, plain), b = motion_file_hash(made.both, chosen);
  ASSERT_TRUE(a && b);
  EXPECT_NE(*a, *b);
}

}  // namespace
}  // namespace ps
