#include "retrieval/weights.hpp"

#include <algorithm>
#include <array>

#include "features/feature_joints.hpp"

namespace ps {

namespace {

constexpr std::array<std::string_view, kLimbCount> kLimbNames = {
    "left_arm", "right_arm", "left_leg", "right_leg", "torso"};

void set_limb(Eigen::VectorXf& weights, Limb limb, float value) {
  for (int joint : limb_joints(limb)) weights.segment<3>(3 * joint).setConstant(value);
}

}  // namespace

std::string_view limb_name(Limb limb) { return kLimbNames[static_cast<std::size_t>(limb)]; }

std::vector<int> limb_joints(Limb limb) {
  using J = FeatureJoint;
  auto ids = [](std::initializer_list<J> joints) {
    std::vector<int> out;
    for (J j : joints) out.push_back(static_cast<int>(j));
    return out;
  };
  switch (limb) {
    case Limb::left_arm: return ids({J::left_shoulder, J::left_elbow, J::left_hand});
    case Limb::right_arm: return ids({J::right_shoulder, J::right_elbow, J::right_hand});
    case Limb::left_leg: return ids({J::left_hip, J::left_knee, J::left_foot});
    case Limb::right_leg: return ids({J::right_hip, J::right_knee, J::right_foot});
    case Limb::torso: return ids({J::neck, J::head});
  }
  return {};
}

Expected<std::vector<Limb>> parse_limbs(std::string_view text) {
  std::vector<Limb> out;
  if (text == "all") {
    for (int i = 0; i < kLimbCount; ++i) out.push_back(static_cast<Limb>(i));
    return out;
  }
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string_view name = text.substr(start, comma - start);
    const auto it = std::find(kLimbNames.begin(), kLimbNames.end(), name);
    if (it == kLimbNames.end()) {
      return make_error(ErrorKind::usage,
                        "unknown limb '{}' (expected left_arm, right_arm, left_leg, right_leg, torso, all or auto)",
                        name);
    }
    const auto limb = static_cast<Limb>(it - kLimbNames.begin());
    if (std::find(out.begin(), out.end(), limb) != out.end()) {
      return make_error(ErrorKind::usage, "limb '{}' is listed twice", name);
    }
    out.push_back(limb);
    start = comma + 1;
  }
  return out;
}

Eigen::VectorXf limb_weights(const std::vector<Limb>& limbs, float floor) {
  Eigen::VectorXf weights = Eigen::VectorXf::Constant(kFeatureDims, floor);
  for (Limb limb : limbs) set_limb(weights, limb, 1.0f);
  return weights;
}

Eigen::VectorXf auto_limb_weights(const Eigen::VectorXf& velocity_histogram, float floor) {
  // Motion per joint of each limb (the torso has two joints, the limbs three).
  std::array<double, kLimbCount> motion{};
  for (int l = 0; l < kLimbCount; ++l) {
    const auto joints = limb_joints(static_cast<Limb>(l));
    for (int joint : joints) {
      motion[static_cast<std::size_t>(l)] += velocity_histogram.segment<3>(3 * joint).cast<double>().sum();
    }
    motion[static_cast<std::size_t>(l)] /= static_cast<double>(joints.size());
  }
  const double most = *std::max_element(motion.begin(), motion.end());
  Eigen::VectorXf weights = Eigen::VectorXf::Ones(kFeatureDims);
  if (!(most > 0)) return weights;
  for (int l = 0; l < kLimbCount; ++l) {
    // Cubed: a limb moving half as much as the most active one weighs 1/8. Sharper
    // weights ranked the simulated puppeteer's targets better in `eval` (mean rank of
    // DTW+Jvh on the AMC index 5.22 with the plain share, 5.03 squared, 4.99 cubed).
    const double share = motion[static_cast<std::size_t>(l)] / most;
    set_limb(weights, static_cast<Limb>(l), std::max(floor, static_cast<float>(share * share * share)));
  }
  return weights;
}

Expected<LimbChoice> LimbChoice::parse(std::string_view text) {
  if (text == "auto") return automatic();
  if (text.empty() || text == "all") return all();
  auto limbs = parse_limbs(text);
  if (!limbs) return limbs.take_error();
  return LimbChoice{Mode::listed, std::move(*limbs)};
}

std::string LimbChoice::text() const {
  switch (mode) {
    case Mode::automatic: return "auto";
    case Mode::all: return "all";
    case Mode::listed: break;
  }
  std::string out;
  for (const Limb limb : limbs) out += (out.empty() ? "" : ",") + std::string(limb_name(limb));
  return out;
}

Eigen::VectorXf LimbChoice::weights(const Eigen::VectorXf& query_histogram) const {
  switch (mode) {
    case Mode::automatic: return auto_limb_weights(query_histogram);
    case Mode::all: return {};
    case Mode::listed: break;
  }
  return limb_weights(limbs);
}

}  // namespace ps
