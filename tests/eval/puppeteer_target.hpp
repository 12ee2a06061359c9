// What the puppeteers' tests share: a real target to perform, and how much a take's
// puppet angle varies.
#pragma once

#include <utility>

#include <gtest/gtest.h>

#include "io/motion_file.hpp"
#include "puppet/take_file.hpp"
#include "support/data.hpp"

namespace ps::test {

// 3 s of boxing from CMU 14_06.
inline Clip boxing_target() {
  auto clip = read_motion(cmu("asf-amc/14/14_06.amc"));
  EXPECT_TRUE(clip) << clip.error().describe();
  if (!clip) return Clip{};
  auto part = slice(*clip, 600, 960);
  EXPECT_TRUE(part);
  return part ? std::move(*part) : Clip{};
}

// The variance of puppet angle `angle` over the take's samples.
inline double angle_variance(const Take& take, int angle) {
  double sum = 0, sq = 0;
  for (const auto& pose : take.poses) {
    const double v = puppet_angle(pose, angle);
    sum += v;
    sq += v * v;
  }
  const double n = take.samples();
  return sq / n - (sum / n) * (sum / n);
}

}  // namespace ps::test
