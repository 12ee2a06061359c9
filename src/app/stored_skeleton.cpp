#include "app/stored_skeleton.hpp"
#include "core/json_text.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

namespace ps {

std::string skeleton_json(const Skeleton& skeleton, const JointMapping* mapping,
                          std::span<const Quat> torso_pose) {
  nlohmann::json joints = nlohmann::json::array();
  for (int j = 0; j < skeleton.size(); ++j) {
    const Vec3& offset = skeleton.offset_m(j);
    joints.push_back({{"name", skeleton.joint_name(j)},
                      {"parent", skeleton.parent(j)},
                      {"offset_m", {offset.x(), offset.y(), offset.z()}},
                      {"end_site", skeleton.is_end_site(j)}});
  }
  nlohmann::json out{{"joints", std::move(joints)}};
  // Only with a mapping, so that a skeleton imported without one keeps the JSON (and
  // the row) it had before mappings were stored.
  if (mapping != nullptr && !mapping->empty()) out["mapping"] = *mapping;
  if (!torso_pose.empty()) {
    nlohmann::json pose = nlohmann::json::array();
    for (const Quat& q : torso_pose) pose.push_back({q.w(), q.x(), q.y(), q.z()});
    out["torso_pose"] = std::move(pose);
  }
  return json_text(out);
}

Expected<StoredSkeleton> skeleton_from_json(const std::string& json) {
  RawSkeleton raw;
  StoredSkeleton out;
  try {
    const auto parsed = nlohmann::json::parse(json);
    for (const auto& joint : parsed.at("joints")) {
      const auto& offset = joint.at("offset_m");
      raw.add(joint.at("name").get<std::string>(), joint.at("parent").get<int>(),
              Vec3(offset.at(0).get<double>(), offset.at(1).get<double>(), offset.at(2).get<double>()),
              joint.at("end_site").get<bool>());
    }
    if (parsed.contains("mapping")) {
      auto mapping = parse_joint_mapping(parsed["mapping"].dump(), "the index's joint mapping");
      if (!mapping) return mapping.take_error();
      out.mapping = std::move(*mapping);
    }
    if (parsed.contains("torso_pose")) {
      for (const auto& q : parsed.at("torso_pose")) {
        const Quat rotation(q.at(0).get<double>(), q.at(1).get<double>(), q.at(2).get<double>(),
                            q.at(3).get<double>());
        if (!(std::abs(rotation.norm() - 1.0) < 1e-3)) {
          return make_error(ErrorKind::bad_input, "the index's skeleton is corrupt: its torso pose holds a "
                                                  "rotation that is not a unit quaternion");
        }
        out.torso_pose.push_back(rotation);
      }
      if (out.torso_pose.size() != raw.joints.size()) {
        return make_error(ErrorKind::bad_input, "the index's skeleton is corrupt: a torso pose of {} joints for {}",
                          out.torso_pose.size(), raw.joints.size());
      }
    }
  } catch (const nlohmann::json::exception& e) {
    return make_error(ErrorKind::bad_input, "the index's skeleton is corrupt: {}", e.what());
  }
  auto skeleton = Skeleton::build(raw);
  if (!skeleton) return skeleton.take_error();
  out.skeleton = std::make_shared<const Skeleton>(std::move(*skeleton));
  return out;
}

Expected<std::shared_ptr<const QuerySkeleton>> QuerySkeleton::create(StoredSkeleton stored) {
  if (!stored.skeleton) {
    return make_error(ErrorKind::usage,
                      "the index has no human skeleton to retarget the puppet to; import clips first");
  }
  auto retargeter = Retargeter::create(stored.skeleton, stored.mapping_or_null(), stored.torso_pose);
  if (!retargeter) return retargeter.take_error();
  auto extractor = FeatureExtractor::create(stored.skeleton, stored.mapping_or_null());
  if (!extractor) return extractor.take_error();
  return std::shared_ptr<const QuerySkeleton>(
      new QuerySkeleton(std::move(stored), std::move(*retargeter), std::move(*extractor)));
}

Expected<FeatureMatrix> QuerySkeleton::take_features(const Take& take, double fps,
                                                     double min_seconds) const {
  const double length_s = take.times_s.empty() ? 0.0 : take.times_s.back() - take.times_s.front();
  if (length_s < min_seconds) {
    return file_error(ErrorKind::usage, take.source,
                      "the take lasts {:.3f} s; perform the motion for at least {} s", length_s,
                      min_seconds);
  }
  auto poses = resample_take(take, fps);
  if (!poses) return poses.take_error();
  return pose_features(*poses, fps);
}

Expected<FeatureMatrix> QuerySkeleton::pose_features(std::span<const PuppetPose> poses,
                                                     double fps) const {
  auto clip = retargeter_.clip(poses, fps);
  if (!clip) return clip.take_error();
  return extractor_.run(*clip);
}

}  // namespace ps
