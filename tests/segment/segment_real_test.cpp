// PPCA segmentation of the staged CMU AMC clips: the number and lengths of the
// behaviours over all 111 clips, short clips staying whole, determinism, and the
// quaternion representation.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>

#include "io/motion_file.hpp"
#include "segment/segment.hpp"
#include "support/cmu_clip.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

void expect_tiling(const std::vector<Segment>& segments, int frames, const std::string& name) {
  ASSERT_FALSE(segments.empty()) << name;
  EXPECT_EQ(segments.front().start_frame, 0) << name;
  EXPECT_EQ(segments.back().end_frame, frames) << name;
  for (std::size_t i = 1; i < segments.size(); ++i) {
    EXPECT_EQ(segments[i].start_frame, segments[i - 1].end_frame) << name;
    EXPECT_LT(segments[i].start_frame, segments[i].end_frame) << name;
  }
}

TEST(SegmentRealData, ClipErrorsAreReported) {
  Clip clip = test::load_cmu("asf-amc/16/16_49.amc");
  ASSERT_GT(clip.frames, 0);
  SegmentSettings bad;
  bad.peak_threshold = -1.0;
  EXPECT_FALSE(segment_clip(clip, bad));
  Clip broken = clip;
  broken.rotations.pop_back();  // shapes no longer agree
  EXPECT_FALSE(segment_clip(broken));
}

TEST(SegmentRealData, ShortClipStaysWhole) {
  // 16_49 is 127 frames (1.06 s), too short for two behaviours.
  const Clip clip = test::load_cmu("asf-amc/16/16_49.amc");
  ASSERT_GT(clip.frames, 0);
  auto segments = segment_clip(clip);
  ASSERT_TRUE(segments) << segments.error().describe();
  EXPECT_EQ(*segments, (std::vector<Segment>{{0, clip.frames}}));
}

TEST(SegmentRealData, LongClipIsCutDeterministically) {
  // 14_06: jumping jacks, jog, squats, side twists, stretches (44.6 s).
  const Clip clip = test::load_cmu("asf-amc/14/14_06.amc");
  ASSERT_GT(clip.frames, 0);
  auto first = segment_clip(clip);
  auto second = segment_clip(clip);
  ASSERT_TRUE(first && second);
  EXPECT_EQ(*first, *second);
  expect_tiling(*first, clip.frames, "14_06");
  // Five named activities and the transitions between them.
  EXPECT_GE(first->size(), 5u);
  EXPECT_LE(first->size(), 25u);
}

TEST(SegmentRealData, QuaternionRepresentationSegmentsToo) {
  const Clip clip = test::load_cmu("asf-amc/13/13_30.amc");
  ASSERT_GT(clip.frames, 0);
  auto input = segment_input(clip, SegmentRepresentation::joint_quaternions);
  ASSERT_TRUE(input) << input.error().describe();
  EXPECT_EQ(input->rows(), clip.frames);
  ASSERT_EQ(input->cols() % 4, 0);
  // CMU skeletons rotate 25 or 26 joints besides the root (the fingers and thumbs are
  // often still); each is 4 numbers of unit length, kept in one hemisphere over time.
  EXPECT_GE(input->cols(), 4 * 20);
  EXPECT_LE(input->cols(), 4 * 30);
  for (Eigen::Index f = 1; f < input->rows(); f += 97) {
    for (Eigen::Index j = 0; j < input->cols(); j += 4) {
      const Eigen::Vector4f now = input->block<1, 4>(f, j).transpose();
      const Eigen::Vector4f before = input->block<1, 4>(f - 1, j).transpose();
      EXPECT_NEAR(now.norm(), 1.0f, 1e-4f);
      EXPECT_GE(now.dot(before), 0.0f);
    }
  }
  SegmentSettings settings;
  settings.representation = SegmentRepresentation::joint_quaternions;
  auto segments = segment_clip(clip, settings);
  ASSERT_TRUE(segments) << segments.error().describe();
  expect_tiling(*segments, clip.frames, "13_30");
  EXPECT_GE(segments->size(), 2u);
}

// The density the puppet paper reports for its database (269 behaviours in 932 s of
// CMU subject 14, one per 3.5 s): the 699 s of staged clips should give roughly 150 to
// 280 behaviours of about 1 to 10 s, none shorter than 0.5 s.
TEST(SegmentRealData, AllStagedAmcClipsSegmentIntoBehaviours) {
  const auto files = test::data_files(".amc");
  if (files.empty()) GTEST_SKIP() << "no staged AMC clips under " << test::data_dir();
  int behaviours = 0;
  int whole_clips = 0;
  int long_behaviours = 0;  // over 10 s
  double total_s = 0.0;
  double shortest_s = 1e9;
  double longest_s = 0.0;
  for (const auto& file : files) {
    auto clip = read_motion(file);
    ASSERT_TRUE(clip) << clip.error().describe();
    auto segments = segment_clip(*clip);
    ASSERT_TRUE(segments) << file << ": " << segments.error().describe();
    const std::string name = file.stem().string();
    expect_tiling(*segments, clip->frames, name);
    if (segments->size() == 1) ++whole_clips;
    for (const Segment& segment : *segments) {
      const double seconds = segment.frames() / clip->fps;
      // A clip shorter than 0.5 s could only stay whole; none of the staged ones is.
      EXPECT_GE(seconds, 0.5) << name << " frames " << segment.start_frame << "-"
                              << segment.end_frame;
      shortest_s = std::min(shortest_s, seconds);
      longest_s = std::max(longest_s, seconds);
      if (seconds > 10.0) ++long_behaviours;
      total_s += seconds;
      ++behaviours;
    }
  }
  const double mean_s = total_s / behaviours;
  std::cout << "segmented " << files.size() << " clips (" << total_s << " s) into " << behaviours
            << " behaviours: mean " << mean_s << " s, shortest " << shortest_s << " s, longest "
            << longest_s << " s, " << long_behaviours << " over 10 s, " << whole_clips
            << " clips left whole\n";
  RecordProperty("clips", static_cast<int>(files.size()));
  RecordProperty("behaviours", behaviours);
  RecordProperty("mean_ms", static_cast<int>(1000 * mean_s));
  RecordProperty("shortest_ms", static_cast<int>(1000 * shortest_s));
  RecordProperty("longest_ms", static_cast<int>(1000 * longest_s));
  EXPECT_EQ(files.size(), 111u);
  EXPECT_GE(behaviours, 150);
  EXPECT_LE(behaviours, 280);
  EXPECT_GE(mean_s, 1.0);
  EXPECT_LE(mean_s, 10.0);
  // Behaviours are about 1 to 10 s: allow a few long stretches of one activity.
  EXPECT_LE(long_behaviours, behaviours / 20);
}

}  // namespace
}  // namespace ps
