// Resampling: frame counts, quaternion interpolation, and real clips.
#include <gtest/gtest.h>

#include <cmath>

#include "features/body_features.hpp"
#include "features/resample.hpp"
#include "io/motion_file.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

Clip two_frame_clip(const Quat& a, const Quat& b) {
  RawSkeleton raw;
  raw.add("root", -1, Vec3::Zero());
  raw.add("tip", 0, Vec3(0, 0, 1), true);
  Clip clip;
  clip.skeleton = std::make_shared<Skeleton>(*Skeleton::build(raw));
  clip.fps = 1.0;
  clip.frames = 2;
  clip.translated_joints = {0};
  clip.rotations = {a, Quat::Identity(), b, Quat::Identity()};
  clip.translations = {Vec3::Zero(), Vec3(2, 0, 0)};
  return clip;
}

TEST(Resample, RejectsBadRates) {
  const Clip clip = two_frame_clip(Quat::Identity(), Quat::Identity());
  EXPECT_FALSE(resample(clip, 0.0));
  EXPECT_FALSE(resample(clip, -30.0));
  EXPECT_FALSE(resample(clip, std::nan("")));
  EXPECT_EQ(resample(clip, 0.0).error().kind, ErrorKind::usage);
}

// A clip whose rate and length would make a huge output (a BVH that declared
// "Frame Time: 1e308" once reached here) is refused before anything is allocated.
TEST(Resample, RefusesOutputsOverTheLimits) {
  Clip clip = two_frame_clip(Quat::Identity(), Quat::Identity());
  clip.source = "slow.bvh";
  for (const double source_fps : {1e-308, 1e-6, 1e-5}) {
    clip.fps = source_fps;  // two frames 1 / source_fps seconds apart
    const auto out = resample(clip, 30.0);
    ASSERT_FALSE(out) << source_fps;
    EXPECT_EQ(out.error().kind, ErrorKind::bad_input);
    EXPECT_EQ(out.error().file, "slow.bvh");
    EXPECT_NE(out.error().message.find("would be more than"), std::string::npos) << out.error().message;
  }
  EXPECT_EQ(resampled_frame_count(2, 1e-308, 30.0), kMaxResampledFrames + 1);
  EXPECT_EQ(resampled_frame_count(2, 0.0, 30.0), kMaxResampledFrames + 1);  // infinite span
  // Under the frame cap but over the sample cap: 300000 frames x (30 joints + 1).
  RawSkeleton raw;
  raw.add("j0", -1, Vec3::Zero());
  for (int j = 1; j < 30; ++j) raw.add("j" + std::to_string(j), j - 1, Vec3(0, 0.1, 0));
  Clip wide;
  wide.skeleton = std::make_shared<Skeleton>(*Skeleton::build(raw));
  wide.frames = 2;
  wide.translated_joints = {0};
  wide.rotations.assign(60, Quat::Identity());
  wide.translations.assign(2, Vec3::Zero());
  wide.fps = 30.0 / 299999.0;
  EXPECT_EQ(resampled_frame_count(2, wide.fps, 30.0), 300000);
  EXPECT_FALSE(resample(wide, 30.0));
  wide.fps = 30.0 / 9999.0;
  EXPECT_TRUE(resample(wide, 30.0));
  clip.fps = 1.0 / 10.0;  // the slowest BVH rate: fine
  const auto fine = resample(clip, 30.0);
  ASSERT_TRUE(fine) << fine.error().describe();
  EXPECT_EQ(fine->frames, 301);
  clip.fps = std::nan("");
  EXPECT_FALSE(resample(clip, 30.0));
}

TEST(Resample, FrameCounts) {
  EXPECT_EQ(resampled_frame_count(0, 120, 30), 0);
  EXPECT_EQ(resampled_frame_count(1, 120, 30), 1);
  EXPECT_EQ(resampled_frame_count(121, 120, 30), 31);  // exactly 1 s: both ends kept
  EXPECT_EQ(resampled_frame_count(120, 120, 30), 30);
  EXPECT_EQ(resampled_frame_count(61, 60, 120), 121);
}

TEST(Resample, InterpolatesRotationsOnTheSphereNotInEuler) {
  // 170 and -170 degrees about Y: the halfway pose is 180 degrees, where averaging
  // Euler angles would give 0.
  const Clip clip = two_frame_clip(axis_rotation(Axis::y, deg_to_rad(170)),
                                   axis_rotation(Axis::y, deg_to_rad(-170)));
  const auto out = resample(clip, 2.0);
  ASSERT_TRUE(out);
  ASSERT_EQ(out->frames, 3);
  EXPECT_NEAR(out->rotations[2].angularDistance(axis_rotation(Axis::y, kPi)), 0.0, 1e-9);
  EXPECT_NEAR((out->translations[1] - Vec3(1, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(out->rotations[4].angularDistance(clip.rotations[2]), 0.0, 1e-12);
  EXPECT_TRUE(out->validate());
}

TEST(Resample, RealClipTo30HzKeepsEveryFourthFrame) {
  const auto clip = read_motion(test::cmu("asf-amc/14/14_06.amc"));
  ASSERT_TRUE(clip) << clip.error().describe();
  const auto out = resample(*clip, 30.0);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->frames, (clip->frames - 1) / 4 + 1);
  const auto extractor = FeatureExtractor::create(clip->skeleton);
  ASSERT_TRUE(extractor);
  const FeatureMatrix original = extractor->run(*clip);
  const FeatureMatrix resampled = extractor->run(*out);
  float worst = 0;
  for (int k = 0; k < out->frames; ++k) {
    worst = std::max(worst, (resampled.row(k) - original.row(4 * k)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-5f);
  // Upsampling a real clip: each new frame lies between its neighbours' features.
  const auto up = resample(*slice(*clip, 0, 50), 240.0);
  ASSERT_TRUE(up);
  EXPECT_EQ(up->frames, 99);
  const FeatureMatrix fine = extractor->run(*up);
  for (int k = 1; k < 98; k += 2) {
    const auto mid = 0.5f * (original.row(k / 2) + original.row(k / 2 + 1));
    EXPECT_LT((fine.row(k) - mid).cwiseAbs().maxCoeff(), 0.01f) << k;
  }
}

}  // namespace
}  // namespace ps
