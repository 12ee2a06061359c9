// Root paths for previews (app/preview.hpp) on real CMU motion, checked against the
// clip itself: a walk (02_01) travels as far as its root does in the file, turning the
// whole clip about the vertical axis changes nothing (the path is relative to the first
// frame), and the feet stay on the ground.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <numbers>

#include "app/import.hpp"
#include "app/preview.hpp"
#include "app/query.hpp"
#include "features/body_features.hpp"
#include "features/resample.hpp"
#include "io/motion_file.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

TEST(RootPath, AWalkTravelsAsItsRootDoes) {
  const auto dir = std::filesystem::temp_directory_path() / ("ps_preview_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ImportSettings settings;
  settings.inputs = {test::cmu("asf-amc/02/02_01.amc")};
  settings.db = dir / "index.db";
  const auto report = run_import(settings, nullptr);
  ASSERT_TRUE(report) << report.error().describe();
  auto index = Index::open(dir / "index.db", false);
  ASSERT_TRUE(index);
  auto loaded = load_index(*index, RetrievalSettings{});
  ASSERT_TRUE(loaded) << loaded.error().describe();

  // The clip's own root track, at the index rate, for comparison.
  auto clip = read_motion(test::cmu("asf-amc/02/02_01.amc"));
  ASSERT_TRUE(clip);
  auto resampled = resample(*clip, loaded->feature_fps);
  ASSERT_TRUE(resampled);
  auto extractor = FeatureExtractor::create(resampled->skeleton);
  ASSERT_TRUE(extractor);
  FeatureMatrix joints(resampled->frames, kFeatureDims);
  Eigen::MatrixX4f world(resampled->frames, 4);
  extractor->run(*resampled, 0, joints, world);

  double farthest = 0;
  for (std::size_t b = 0; b < loaded->behaviors.size(); ++b) {
    const BehaviorEntry& entry = loaded->behaviors[b];
    const int frames = static_cast<int>(loaded->set->model(static_cast<int>(b)).features.rows());
    auto path = behavior_root_path(*loaded, *index, entry.id, frames);
    ASSERT_TRUE(path) << path.error().describe();
    ASSERT_EQ(path->rows(), frames);
    EXPECT_NEAR((*path)(0, 0), 0, 1e-5);
    EXPECT_NEAR((*path)(0, 2), 0, 1e-5);
    EXPECT_NEAR((*path)(0, 3), 0, 1e-5);
    // Distances along the ground are those of the clip's root (a rotation and a shift).
    const int first = static_cast<int>(std::lround(entry.start_frame * loaded->feature_fps / entry.fps));
    const int last = std::min<int>(first + frames - 1, static_cast<int>(world.rows()) - 1);
    const double travelled = std::hypot((*path)(last - first, 0), (*path)(last - first, 2));
    const double in_file = std::hypot(world(last, 0) - world(first, 0), world(last, 2) - world(first, 2));
    EXPECT_NEAR(travelled, in_file, 0.05) << "behaviour " << entry.id;
    farthest = std::max(farthest, travelled);
    // The lowest foot of the behaviour is on the ground: y is the pelvis's height.
    float lowest = 10;
    for (int f = 0; f < frames; ++f) {
      const auto& x = loaded->set->model(static_cast<int>(b)).features;
      for (const FeatureJoint foot : {FeatureJoint::left_foot, FeatureJoint::right_foot}) {
        lowest = std::min(lowest, (*path)(f, 1) + x(f, 3 * static_cast<int>(foot) + 1));
      }
      EXPECT_LE(std::abs((*path)(f, 3)), std::numbers::pi_v<float> + 1e-4f);
    }
    EXPECT_NEAR(lowest, 0.0f, 0.03f);
  }
  EXPECT_GT(farthest, 2.0) << "02_01 is a walk across the room";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ps
