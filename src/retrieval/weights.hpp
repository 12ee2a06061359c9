// Per-feature-dimension weights for partial-body queries (paper section 6: users
// often perform only one or two limbs with the puppet). A limb's three (torso: two)
// joints share one weight; every metric accepts the resulting 42 weights
// (metric.hpp says how each uses them).
#pragma once

#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"

namespace ps {

enum class Limb : int { left_arm = 0, right_arm, left_leg, right_leg, torso };
constexpr int kLimbCount = 5;

// "left_arm", "right_arm", "left_leg", "right_leg", "torso".
std::string_view limb_name(Limb limb);
// The feature joints of a limb: arms shoulder/elbow/hand, legs hip/knee/foot, torso
// neck/head.
std::vector<int> limb_joints(Limb limb);

// A comma-separated list of limb names ("left_arm,right_arm"); usage error naming an
// unknown or repeated one. "all" means every limb.
Expected<std::vector<Limb>> parse_limbs(std::string_view text);

// The listed limbs weigh 1, the others `floor` (in (0, 1]).
Eigen::VectorXf limb_weights(const std::vector<Limb>& limbs, float floor = 0.1f);

// --limbs auto: each limb weighs the cube of its motion (the query's velocity histogram
// per joint) relative to the most active limb, but at least `floor`, so still limbs
// still count a little.
// A query that does not move at all gets all ones.
Eigen::VectorXf auto_limb_weights(const Eigen::VectorXf& velocity_histogram, float floor = 0.1f);

}  // namespace ps
