// BVH reader, second half: turns the parsed hierarchy into a skeleton (choosing the
// length unit) and reads the MOTION lines straight into the clip's arrays.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "io/bvh.hpp"
#include "io/bvh_internal.hpp"

namespace ps::bvh_detail {

namespace {

// How one joint's channels become its local rotation and translation.
struct Mover {
  int built = 0;          // joint index in the built skeleton
  int slot = -1;          // index among the clip's translated joints, -1 if none
  std::size_t first = 0;  // its first value on a motion line
  std::vector<ChannelSpec> channels;
  Vec3 offset_m = Vec3::Zero();
  bool three_rotations = false;  // exactly "A B C" rotations: use euler_to_quat
  std::array<Axis, 3> axes{};
};

}  // namespace

Expected<Clip> read_bvh_motion(BvhHeader& header, TextScanner& scan, std::string_view text,
                               const ReadOptions& options) {
  const std::string& file = scan.file_name();
  RawSkeleton raw;
  // The stem names the skeleton in JSON output: bytes of a path that is not UTF-8
  // become U+FFFD.
  raw.name = valid_utf8(std::filesystem::path(file).stem().string());
  std::vector<int> parsed_to_raw(header.joints.size(), -1);
  std::size_t total_channels = 0;
  for (std::size_t i = 0; i < header.joints.size(); ++i) {
    const ParsedJoint& joint = header.joints[i];
    total_channels += joint.channels.size();
    if (joint.end_site && joint.offset.isZero(0.0)) continue;  // the writer's leaf marker
    std::string name = joint.name;
    if (joint.end_site) {
      const std::string base = header.joints[joint.parent].name + "_end";
      name = base;
      for (int n = 2; header.name_lines.count(name) != 0; ++n) name = fmt::format("{}_{}", base, n);
      header.name_lines.emplace(name, joint.line);
    }
    const int parent = joint.parent < 0 ? -1 : parsed_to_raw[joint.parent];
    parsed_to_raw[i] = raw.add(std::move(name), parent, joint.offset, joint.end_site);
  }
  if (total_channels == 0) {
    return input_error(file, header.frames_line, 0, "the hierarchy declares no channels");
  }

  // The rest pose's extent in file units along its longest axis (raw joints are in
  // file order: parents first): its height for a Y-up or Z-up rig standing at rest,
  // its arm span or its bones' length for a rig whose rest pose lies along one axis.
  std::vector<Vec3> rest(raw.joints.size());
  Vec3 low = Vec3::Constant(INFINITY);
  Vec3 high = Vec3::Constant(-INFINITY);
  for (std::size_t i = 0; i < raw.joints.size(); ++i) {
    const RawJoint& joint = raw.joints[i];
    rest[i] = joint.parent < 0 ? joint.offset_m : rest[joint.parent] + joint.offset_m;
    low = low.cwiseMin(rest[i]);
    high = high.cwiseMax(rest[i]);
  }
  const double unit = options.bvh_unit_m.value_or(guess_bvh_unit_m((high - low).maxCoeff()));
  for (RawJoint& joint : raw.joints) joint.offset_m *= unit;

  std::vector<int> raw_to_built;
  auto skeleton = Skeleton::build(raw, &raw_to_built);
  if (!skeleton) {
    Error error = skeleton.take_error();
    if (error.file.empty()) error.file = file;
    return error;
  }
  Clip clip;
  clip.skeleton = std::make_shared<const Skeleton>(std::move(*skeleton));
  clip.fps = 1.0 / header.frame_time;
  clip.format = "bvh";
  clip.source = file;

  std::vector<Mover> movers;
  std::size_t first = 0;
  for (std::size_t i = 0; i < header.joints.size(); ++i) {
    const ParsedJoint& joint = header.joints[i];
    const std::size_t begin = first;
    first += joint.channels.size();
    if (joint.channels.empty() && i != 0) continue;
    Mover mover;
    mover.built = raw_to_built[parsed_to_raw[i]];
    mover.first = begin;
    mover.channels = joint.channels;
    mover.offset_m = joint.offset * unit;
    const bool moves = i == 0 || std::any_of(joint.channels.begin(), joint.channels.end(),
                                             [](const ChannelSpec& c) { return c.position; });
    if (moves) clip.translated_joints.push_back(mover.built);
    const auto rotations = std::count_if(joint.channels.begin(), joint.channels.end(),
                                         [](const ChannelSpec& c) { return !c.position; });
    if (rotations == 3) {
      mover.three_rotations = true;
      const std::size_t r0 = joint.channels.size() - 3;  // positions come first
      for (std::size_t k = 0; k < 3; ++k) mover.axes[k] = joint.channels[r0 + k].axis;
    }
    movers.push_back(std::move(mover));
  }
  std::sort(clip.translated_joints.begin(), clip.translated_joints.end());
  for (Mover& mover : movers) {
    const auto it =
        std::lower_bound(clip.translated_joints.begin(), clip.translated_joints.end(), mover.built);
    if (it != clip.translated_joints.end() && *it == mover.built) {
      mover.slot = static_cast<int>(it - clip.translated_joints.begin());
    }
  }

  // Never trust the frame count for allocation: a motion line takes at least two
  // bytes per channel, so the rest of the file bounds how many lines it can hold.
  // (A count beyond that is reported below, with the real number of lines.)
  const auto line_end =
      static_cast<std::size_t>(scan.line().data() - text.data()) + scan.line().size();
  const std::size_t max_lines = (text.size() - line_end) / (2 * total_channels);
  const std::size_t reserved = std::min(static_cast<std::size_t>(header.frames), max_lines);
  clip.rotations.reserve(reserved * static_cast<std::size_t>(clip.joint_count()));
  clip.translations.reserve(reserved * clip.translated_joints.size());
  const auto joint_count = static_cast<std::size_t>(clip.joint_count());

  std::vector<double> values(total_channels);
  long long lines = 0;
  std::string_view token;
  while (scan.next_line()) {
    if (!scan.next_token(token)) continue;  // blank line
    if (lines == header.frames) {
      return scan.error_at(token, "more motion lines than 'Frames: {}' (line {})", header.frames,
                           header.frames_line);
    }
    std::size_t count = 0;
    do {
      if (count < total_channels) {
        auto value = scan.parse_double(token);
        if (!value) return value.take_error();
        values[count] = *value;
      }
      ++count;
    } while (scan.next_token(token));
    if (count != total_channels) {
      return scan.error_here("motion line has {} numbers, but the hierarchy has {} channels", count,
                             total_channels);
    }
    const std::size_t rotation_base = clip.rotations.size();
    const std::size_t translation_base = clip.translations.size();
    clip.rotations.resize(rotation_base + joint_count, Quat::Identity());
    clip.translations.resize(translation_base + clip.translated_joints.size());
    for (const Mover& mover : movers) {
      const double* v = values.data() + mover.first;
      Vec3 position = mover.offset_m;
      Quat rotation = Quat::Identity();
      for (std::size_t k = 0; k < mover.channels.size(); ++k) {
        const ChannelSpec& channel = mover.channels[k];
        if (channel.position) {
          position[static_cast<int>(channel.axis)] = v[k] * unit;
        } else if (!mover.three_rotations) {
          rotation = rotation * axis_rotation(channel.axis, deg_to_rad(v[k]));
        }
      }
      if (mover.three_rotations) {
        const double* r = v + mover.channels.size() - 3;
        rotation =
            euler_to_quat(mover.axes, {deg_to_rad(r[0]), deg_to_rad(r[1]), deg_to_rad(r[2])});
      }
      clip.rotations[rotation_base + static_cast<std::size_t>(mover.built)] = rotation;
      if (mover.slot >= 0) {
        clip.translations[translation_base + static_cast<std::size_t>(mover.slot)] = position;
      }
    }
    ++lines;
  }
  if (lines < header.frames) {
    return input_error(file, header.frames_line, header.frames_column,
                       "'Frames: {}' but the file has only {} motion lines", header.frames, lines);
  }
  clip.frames = static_cast<int>(header.frames);
  if (auto valid = clip.validate(); !valid) {
    Error error = valid.take_error();
    if (error.file.empty()) error.file = file;
    return error;
  }
  return clip;
}

}  // namespace ps::bvh_detail
