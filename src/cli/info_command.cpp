// `puppetsearch info FILE...`: what a motion file holds and how its skeleton maps
// onto the 14 feature joints.
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "features/feature_joints.hpp"
#include "io/motion_file.hpp"
#include "core/json_text.hpp"

namespace ps::cli {

namespace {

struct InfoArgs {
  std::vector<std::string> files;
  bool json = false;
  InputOptions input;
};

nlohmann::json describe(const std::string& path, const Clip& clip,
                        const Expected<FeatureJointMap>& map) {
  const Skeleton& skeleton = *clip.skeleton;
  std::vector<std::string> feature_of(skeleton.size());
  if (map) {
    feature_of[map->root] = "root";
    for (int k = 0; k < kFeatureJointCount; ++k) {
      if (k == static_cast<int>(FeatureJoint::head) && map->head_is_neck) continue;
      auto& slot = feature_of[map->joints[k]];
      slot = slot.empty() ? std::string(feature_joint_name(k)) : slot + "," + std::string(feature_joint_name(k));
    }
  }
  nlohmann::json joints = nlohmann::json::array();
  for (int j = 0; j < skeleton.size(); ++j) {
    nlohmann::json joint = {{"name", skeleton.joint_name(j)},
                            {"parent", skeleton.parent(j)},
                            {"end_site", skeleton.is_end_site(j)}};
    const Vec3& offset = skeleton.offset_m(j);
    joint["offset_m"] = {offset.x(), offset.y(), offset.z()};
    if (!feature_of[j].empty()) joint["feature"] = feature_of[j];
    joints.push_back(std::move(joint));
  }
  nlohmann::json out = {{"path", path},
                        {"format", clip.format},
                        {"skeleton", skeleton.name()},
                        {"frames", clip.frames},
                        {"fps", clip.fps},
                        {"duration_s", clip.duration_s()},
                        {"joints", std::move(joints)}};
  if (map) {
    nlohmann::json features = nlohmann::json::object();
    nlohmann::json found_by = nlohmann::json::object();
    features["root"] = skeleton.joint_name(map->root);
    found_by["root"] = map->root_found_by;
    for (int k = 0; k < kFeatureJointCount; ++k) {
      features[std::string(feature_joint_name(k))] = skeleton.joint_name(map->joints[k]);
      found_by[std::string(feature_joint_name(k))] = map->found_by[k];
    }
    out["feature_joints"] = std::move(features);
    out["feature_joints_found_by"] = std::move(found_by);
    out["head_is_neck"] = map->head_is_neck;
  } else {
    out["feature_joints"] = nullptr;
    out["feature_error"] = map.error().message;
  }
  return out;
}

void print_human(const nlohmann::json& info) {
  std::printf("%s\n", info["path"].get<std::string>().c_str());
  std::printf("  format    %s\n", info["format"].get<std::string>().c_str());
  std::printf("  frames    %d at %.6g fps, %.3f s\n", info["frames"].get<int>(),
              info["fps"].get<double>(), info["duration_s"].get<double>());
  int end_sites = 0;
  for (const auto& joint : info["joints"]) end_sites += joint["end_site"].get<bool>() ? 1 : 0;
  std::printf("  skeleton  %s: %zu joints (%d end sites)\n",
              info["skeleton"].get<std::string>().c_str(), info["joints"].size(), end_sites);
  if (info["feature_joints"].is_null()) {
    std::printf("  features  not mapped: %s\n", info["feature_error"].get<std::string>().c_str());
  } else {
    std::printf("  features  how each of the 14 feature joints was found:\n");
    const auto& found_by = info["feature_joints_found_by"];
    for (int k = -1; k < kFeatureJointCount; ++k) {  // the root, then the paper's order
      const std::string name = k < 0 ? "root" : std::string(feature_joint_name(k));
      std::printf("    %-15s %-22s %s\n", name.c_str(),
                  info["feature_joints"].value(name, std::string()).c_str(),
                  found_by.value(name, std::string()).c_str());
    }
  }
  std::printf("  joints   ");
  for (const auto& joint : info["joints"]) {
    const int parent = joint["parent"].get<int>();
    std::printf(" %s%s", joint["name"].get<std::string>().c_str(),
                parent < 0 ? "(root)" : "");
  }
  std::printf("\n");
}

}  // namespace

Run add_info_command(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  auto* command = app.add_subcommand(
      "info", "Show a motion file's format, frames, frame rate, duration and skeleton, and "
              "which joints map to the 14 feature joints");
  command->add_option("FILE", args->files, "motion files (.bvh, .amc); exits 5 if a skeleton is not a humanoid")->required();
  command->add_flag("--json", args->json,
                    "print JSON: an object per file (an array of them when several files are "
                    "given) with path, format, skeleton, frames, fps, duration_s, joints, "
                    "feature_joints");
  add_input_options(*command, args->input);
  return [args] {
    JointMapping mapping;
    auto mapped = args->input.load_mapping(mapping);
    if (!mapped) return report(mapped.error());
    int status = 0;
    nlohmann::json all = nlohmann::json::array();
    for (const auto& file : args->files) {
      const auto path = resolve_input(file);
      auto clip = read_motion(path, args->input.read_options());
      if (!clip) {
        status = report(clip.error());
        continue;
      }
      const auto map = map_feature_joints(*clip->skeleton, *mapped);
      auto info = describe(path.string(), *clip, map);
      if (args->json) {
        all.push_back(std::move(info));
      } else {
        print_human(info);
      }
      if (!map) {  // not a humanoid: say so on stderr too, and exit 5 (unsupported)
        Error error = map.error();
        error.file = path.string();
        const int code = report(error);
        if (status == 0) status = code;
      }
    }
    if (args->json) {
      const auto& out = args->files.size() == 1 && all.size() == 1 ? all[0] : all;
      std::printf("%s\n", json_text(out, 2).c_str());
    }
    return status;
  };
}

}  // namespace ps::cli
