// Per-feature-dimension weights for partial-body queries (paper section 6: users
// often perform only one or two limbs with the puppet). A limb's three (torso: two)
// joints share one weight; every metric accepts the resulting 42 weights
// (metric.hpp says how each uses them).
#pragma once

#include <string>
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

// How a query weighs the limbs: `--limbs auto|all|LIST`, parsed once.
struct LimbChoice {
  enum class Mode { automatic, all, listed } mode = Mode::automatic;
  std::vector<Limb> limbs;  // listed: these weigh 1, the others the floor

  static LimbChoice automatic() { return {}; }
  static LimbChoice all() { return {Mode::all, {}}; }
  // "auto", "all" (or ""), or a list such as "left_arm,right_arm"; usage error naming
  // an unknown or repeated limb.
  static Expected<LimbChoice> parse(std::string_view text);
  // The text parse() reads back: "auto", "all" or the list.
  std::string text() const;
  // The 42 weights for a query whose velocity histogram is `query_histogram`: empty
  // (every limb 1) for all, auto_limb_weights for automatic, limb_weights for a list.
  Eigen::VectorXf weights(const Eigen::VectorXf& query_histogram) const;
  friend bool operator==(const LimbChoice&, const LimbChoice&) = default;
};

}  // namespace ps
