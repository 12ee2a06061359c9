// ASF + AMC to a Clip: the skeleton (root, one joint per bone at its start, an end
// site at every leaf bone's tip), per-frame rotations C * M * C^-1, root and bone
// translations; plus finding the .asf for an .amc and reading both from disk.
//
// Translation dofs: the root's TX TY TZ are absolute world positions in ASF length
// units (a channel missing from the root order keeps the root's rest position). A
// bone's tx ty tz are added to its rest offset, expressed in the bone's axis frame C.
#include <algorithm>
#include <cctype>
#include <memory>

#include "core/file.hpp"
#include "core/text.hpp"
#include "io/asf_amc.hpp"
#include "io/bvh.hpp"

#include <filesystem>

namespace ps {

namespace {

// An axis rotation applied in `order` (order[0] acts first): R_o2 * R_o1 * R_o0.
Quat ordered_rotation(const std::array<Axis, 3>& order, const Vec3& angles_rad) {
  const std::array<Axis, 3> reversed{order[2], order[1], order[0]};
  return euler_to_quat(reversed, {angles_rad[static_cast<int>(order[2])],
                                  angles_rad[static_cast<int>(order[1])],
                                  angles_rad[static_cast<int>(order[0])]});
}

Vec3 radians(const Vec3& deg) { return deg * ps::deg_to_rad(1.0); }

// Where each dof of a bone lands: rotation angles (rx ry rz) and translation (tx ty tz).
struct DofSplit {
  Vec3 angles = Vec3::Zero();
  Vec3 shift = Vec3::Zero();
  bool translates = false;
};

void split_dofs(const std::vector<AsfDof>& dofs, const double* values, double angle_scale,
                DofSplit& out) {
  out.angles.setZero();
  out.shift.setZero();
  for (std::size_t k = 0; k < dofs.size(); ++k) {
    switch (dofs[k]) {
      case AsfDof::rx: out.angles.x() = values[k] * angle_scale; break;
      case AsfDof::ry: out.angles.y() = values[k] * angle_scale; break;
      case AsfDof::rz: out.angles.z() = values[k] * angle_scale; break;
      case AsfDof::tx: out.shift.x() = values[k]; break;
      case AsfDof::ty: out.shift.y() = values[k]; break;
      case AsfDof::tz: out.shift.z() = values[k]; break;
      case AsfDof::l: break;  // rejected by parse_asf
    }
  }
}

bool has_translation(const std::vector<AsfDof>& dofs) {
  return std::any_of(dofs.begin(), dofs.end(), [](AsfDof d) {
    return d == AsfDof::tx || d == AsfDof::ty || d == AsfDof::tz;
  });
}

}  // namespace

Expected<Clip> build_clip(const AsfSkeleton& skeleton, const AmcMotion& motion, double fps) {
  // AMC files carry no rate (120 fps unless the caller knows better); the caller's
  // rate obeys the same limits as a BVH frame time.
  if (!frame_rate_in_range(fps)) {
    return file_error(ErrorKind::usage, motion.file, "frame rate {} fps is outside {} to {} fps", fps,
                      1.0 / kMaxFrameTimeS, 1.0 / kMinFrameTimeS);
  }
  const int bone_count = static_cast<int>(skeleton.bones.size());
  // The layout parse_amc uses: root values, then each bone's in bone order.
  std::vector<int> first_value(bone_count, 0);
  int per_frame = static_cast<int>(skeleton.root_order.size());
  for (int b = 0; b < bone_count; ++b) {
    first_value[b] = per_frame;
    per_frame += static_cast<int>(skeleton.bones[b].dofs.size());
  }
  if (motion.values_per_frame != per_frame || motion.frames < 0 ||
      motion.values.size() != static_cast<std::size_t>(motion.frames) * per_frame) {
    return file_error(ErrorKind::internal, motion.file, "AMC values do not match the ASF skeleton");
  }

  // Raw joints: 0 = root, 1 + b = bone b, then end sites.
  RawSkeleton raw;
  // ASF :name is "VICON" in every CMU file; the file's stem ("14") tells subjects apart.
  raw.name = skeleton.file.empty() ? skeleton.name : valid_utf8(std::filesystem::path(skeleton.file).stem().string());
  raw.add("root", -1, skeleton.root_position_m);
  std::vector<bool> has_child(bone_count, false);
  for (int b = 0; b < bone_count; ++b) {
    const AsfBone& bone = skeleton.bones[b];
    if (bone.parent < -1 || bone.parent >= bone_count) {
      return located_error(ErrorKind::internal, skeleton.file, bone.line, 0, "bone {} has an invalid parent", bone.name);
    }
    Vec3 offset = Vec3::Zero();
    if (bone.parent >= 0) {
      const AsfBone& parent = skeleton.bones[bone.parent];
      offset = parent.length_m * parent.direction;
      has_child[bone.parent] = true;
    }
    raw.add(bone.name, bone.parent + 1, offset);
  }
  for (int b = 0; b < bone_count; ++b) {
    const AsfBone& bone = skeleton.bones[b];
    if (!has_child[b]) raw.add(bone.name + "_end", b + 1, bone.length_m * bone.direction, true);
  }
  std::vector<int> built_index;
  auto built = Skeleton::build(raw, &built_index);
  if (!built) {
    Error error = built.take_error();
    if (error.file.empty()) error.file = skeleton.file;
    return error;
  }

  Clip clip;
  clip.skeleton = std::make_shared<const Skeleton>(std::move(*built));
  clip.fps = fps;
  clip.frames = motion.frames;
  clip.source = motion.file;
  clip.format = "asf/amc";
  const int joints = clip.skeleton->size();

  clip.translated_joints.push_back(built_index[0]);
  for (int b = 0; b < bone_count; ++b) {
    if (has_translation(skeleton.bones[b].dofs)) clip.translated_joints.push_back(built_index[b + 1]);
  }
  std::sort(clip.translated_joints.begin() + 1, clip.translated_joints.end());
  std::vector<int> translation_slot(joints, -1);
  for (std::size_t i = 0; i < clip.translated_joints.size(); ++i) {
    translation_slot[clip.translated_joints[i]] = static_cast<int>(i);
  }
  const std::size_t moved = clip.translated_joints.size();

  // Axis frames: C and C^-1 per bone and for the root.
  const Quat root_c = ordered_rotation(skeleton.root_axis_order, radians(skeleton.root_orientation_deg));
  std::vector<Quat> c(bone_count), c_inverse(bone_count);
  for (int b = 0; b < bone_count; ++b) {
    c[b] = ordered_rotation(skeleton.bones[b].axis_order, radians(skeleton.bones[b].axis_deg));
    c_inverse[b] = c[b].conjugate();
  }

  const double angle_scale = motion.degrees ? deg_to_rad(1.0) : 1.0;
  const double unit = skeleton.length_unit_m;
  clip.rotations.assign(static_cast<std::size_t>(clip.frames) * joints, Quat::Identity());
  clip.translations.resize(static_cast<std::size_t>(clip.frames) * moved);
  DofSplit split;
  for (int f = 0; f < clip.frames; ++f) {
    const double* row = motion.values.data() + static_cast<std::size_t>(f) * per_frame;
    Quat* rotations = clip.rotations.data() + static_cast<std::size_t>(f) * joints;
    Vec3* translations = clip.translations.data() + static_cast<std::size_t>(f) * moved;

    split_dofs(skeleton.root_order, row, angle_scale, split);
    const int root = built_index[0];
    rotations[root] = (root_c * ordered_rotation(skeleton.root_axis_order, split.angles) *
                       root_c.conjugate()).normalized();
    Vec3 root_position = skeleton.root_position_m;
    for (const AsfDof d : skeleton.root_order) {
      if (d == AsfDof::tx) root_position.x() = split.shift.x() * unit;
      if (d == AsfDof::ty) root_position.y() = split.shift.y() * unit;
      if (d == AsfDof::tz) root_position.z() = split.shift.z() * unit;
    }
    translations[0] = root_position;

    for (int b = 0; b < bone_count; ++b) {
      const AsfBone& bone = skeleton.bones[b];
      if (bone.dofs.empty()) continue;
      split_dofs(bone.dofs, row + first_value[b], angle_scale, split);
      const int joint = built_index[b + 1];
      rotations[joint] = (c[b] * ordered_rotation(bone.axis_order, split.angles) * c_inverse[b]).normalized();
      const int slot = translation_slot[joint];
      if (slot > 0) translations[slot] = clip.skeleton->offset_m(joint) + c[b] * (split.shift * unit);
    }
  }
  if (Status valid = clip.validate(); !valid) {
    Error error = valid.take_error();
    if (error.file.empty()) error.file = motion.file;
    return error;
  }
  return clip;
}

Expected<std::filesystem::path> find_asf_for(const std::filesystem::path& amc_path) {
  namespace fs = std::filesystem;
  const fs::path folder = amc_path.has_parent_path() ? amc_path.parent_path() : fs::path(".");
  const std::string stem = amc_path.stem().string();
  fs::path best;
  std::size_t best_length = 0;
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& candidate = it->path();
    std::string ext = candidate.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
    if (ext != ".asf") continue;
    const std::string candidate_stem = candidate.stem().string();
    if (candidate_stem.empty() || candidate_stem.size() <= best_length ||
        stem.compare(0, candidate_stem.size(), candidate_stem) != 0) {
      continue;
    }
    std::error_code file_ec;
    if (!it->is_regular_file(file_ec)) continue;
    best = candidate;
    best_length = candidate_stem.size();
  }
  if (ec) {
    return file_error(ErrorKind::io, amc_path.string(), "cannot list {} to find the skeleton: {}", folder.string(), ec.message());
  }
  if (best_length == 0) {
    std::string tried;
    for (std::size_t n = stem.size(); n > 0; --n) {
      if (!tried.empty()) tried += ", ";
      tried += stem.substr(0, n) + ".asf";
    }
    return file_error(ErrorKind::io, amc_path.string(), "no skeleton for this AMC file: looked in {} for {}", folder.string(), tried);
  }
  return best;
}

Expected<Clip> read_asf_amc(const std::filesystem::path& amc_path, const ReadOptions& options) {
  // The AMC first: a missing AMC is "no such file", not a missing skeleton.
  auto text = read_file(amc_path);
  if (!text) return text.take_error();
  std::filesystem::path asf_path;
  if (options.asf_path) {
    asf_path = *options.asf_path;
  } else {
    auto found = find_asf_for(amc_path);
    if (!found) return found.take_error();
    asf_path = *found;
  }
  auto skeleton = read_asf(asf_path);
  if (!skeleton) return skeleton.take_error();
  auto motion = parse_amc(*text, amc_path.string(), *skeleton);
  if (!motion) return motion.take_error();
  return build_clip(*skeleton, *motion);
}

}  // namespace ps
