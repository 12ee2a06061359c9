// What one fuzz input goes through, shared by the libFuzzer targets (fuzz/*.cpp) and
// the regression test (tests/io/fuzz_regressions_test.cpp) so the two cannot drift.
//
// Each run_* function parses the bytes, and when that succeeds pushes the result down
// the rest of the pipeline: build_clip, Clip::validate, forward kinematics of the
// first and last frame, and format_bvh followed by parse_bvh of the written text.
// It returns the contract violations it saw (empty = fine): an error without a
// message or file name, a written BVH that does not read back, a shape mismatch.
// The fuzz targets abort() on any violation; sanitizers catch the crashes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "io/asf_amc.hpp"
#include "io/assimp_reader.hpp"
#include "io/bvh.hpp"
#include "skeleton/kinematics.hpp"

namespace ps::fuzz {

using Problems = std::vector<std::string>;

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};  // NOLINT: bytes as text
}

// Errors handed out by the readers must say what and where.
inline void check_error(const Error& error, std::string_view stage, Problems& problems) {
  if (error.message.empty()) problems.push_back(fmt::format("{}: error with an empty message", stage));
  if (error.file.empty()) {
    problems.push_back(fmt::format("{}: error without a file name: {}", stage, error.message));
  }
}

// Clip::validate, then forward kinematics of the first and last frame; a crash here
// (out-of-range index, bad span) is what the sanitizers are for.
inline void check_clip(const Clip& clip, std::string_view stage, Problems& problems) {
  if (Status st = clip.validate(); !st) {
    problems.push_back(fmt::format("{}: reader returned a clip that fails validate(): {}", stage,
                                   st.error().describe()));
    return;
  }
  if (clip.frames <= 0) return;
  std::vector<Vec3> positions(static_cast<std::size_t>(clip.joint_count()));
  std::vector<Quat> rotations(static_cast<std::size_t>(clip.joint_count()));
  forward_kinematics(clip, 0, positions, rotations);
  forward_kinematics(clip, clip.frames - 1, positions, rotations);
}

// Joints a BVH round trip keeps: the reader drops End Sites whose offset is zero
// (documented in bvh_writer.cpp), and the writer prints centimetres with 5 decimals,
// so an end site shorter than that in every axis reads back as zero.
inline int kept_joint_count(const Skeleton& skeleton) {
  int kept = 0;
  for (int j = 0; j < skeleton.size(); ++j) {
    const bool zero = (skeleton.offset_m(j) * 100.0).cwiseAbs().maxCoeff() < 5e-6;
    if (j == 0 || !skeleton.is_end_site(j) || !zero) ++kept;
  }
  return kept;
}

// Whatever we can read we must be able to write as BVH and read back, with the same
// number of frames and of joints (but for the zero end sites above).
inline void check_bvh_round_trip(const Clip& clip, std::string_view stage, Problems& problems) {
  const std::string text = format_bvh(clip);
  ReadOptions options;
  options.bvh_unit_m = 0.01;  // the writer writes centimetres
  auto again = parse_bvh(text, "round-trip.bvh", options);
  if (!again) {
    problems.push_back(fmt::format("{}: format_bvh output does not parse: {}", stage,
                                   again.error().describe()));
    return;
  }
  if (again->joint_count() != kept_joint_count(*clip.skeleton) || again->frames != clip.frames) {
    problems.push_back(fmt::format("{}: round trip changed the shape: {} joints x {} frames -> {} x {}",
                                   stage, clip.joint_count(), clip.frames, again->joint_count(),
                                   again->frames));
  }
  check_clip(*again, "round-trip parse_bvh", problems);
}

inline Problems run_bvh(std::string_view text) {
  Problems problems;
  auto clip = parse_bvh(text, "fuzz.bvh");
  if (!clip) {
    check_error(clip.error(), "parse_bvh", problems);
    return problems;
  }
  check_clip(*clip, "parse_bvh", problems);
  if (problems.empty()) check_bvh_round_trip(*clip, "parse_bvh", problems);
  return problems;
}

// Clip of an ASF skeleton in its rest pose: one frame of zeros for every dof.
inline void check_asf(const AsfSkeleton& asf, std::string_view stage, Problems& problems) {
  AmcMotion rest;
  rest.file = "rest.amc";
  rest.frames = 1;
  rest.values_per_frame = static_cast<int>(asf.root_order.size());
  for (const AsfBone& bone : asf.bones) rest.values_per_frame += static_cast<int>(bone.dofs.size());
  rest.values.assign(static_cast<std::size_t>(rest.values_per_frame), 0.0);
  auto clip = build_clip(asf, rest);
  if (!clip) {
    check_error(clip.error(), fmt::format("{} build_clip", stage), problems);
    return;
  }
  check_clip(*clip, stage, problems);
  if (problems.empty()) check_bvh_round_trip(*clip, stage, problems);
}

inline Problems run_asf(std::string_view text) {
  Problems problems;
  auto asf = parse_asf(text, "fuzz.asf");
  if (!asf) {
    check_error(asf.error(), "parse_asf", problems);
    return problems;
  }
  check_asf(*asf, "parse_asf", problems);
  return problems;
}

// The fixed skeleton AMC inputs are read against: CMU's bone names and dofs (so real
// CMU AMC files are useful seeds) with hand-picked, made-up directions and lengths.
inline std::string fuzz_asf_text() {
  struct Bone {
    const char* name;
    const char* parent;
    const char* direction;
    double length;
    const char* dof;  // "" for none
  };
  static constexpr Bone kBones[] = {
      {"lhipjoint", "root", "0.6 -0.8 0.3", 2.5, ""},
      {"lfemur", "lhipjoint", "0.3 -0.95 0", 7.0, "rx ry rz"},
      {"ltibia", "lfemur", "0.3 -0.95 0", 7.2, "rx"},
      {"lfoot", "ltibia", "0.1 -0.3 0.95", 2.2, "rx rz"},
      {"ltoes", "lfoot", "0 0 1", 1.1, "rx"},
      {"rhipjoint", "root", "-0.6 -0.8 0.3", 2.5, ""},
      {"rfemur", "rhipjoint", "-0.3 -0.95 0", 7.0, "rx ry rz"},
      {"rtibia", "rfemur", "-0.3 -0.95 0", 7.2, "rx"},
      {"rfoot", "rtibia", "-0.1 -0.3 0.95", 2.2, "rx rz"},
      {"rtoes", "rfoot", "0 0 1", 1.1, "rx"},
      {"lowerback", "root", "0 1 -0.1", 2.0, "rx ry rz"},
      {"upperback", "lowerback", "0 1 0", 2.0, "rx ry rz"},
      {"thorax", "upperback", "0 1 0", 2.0, "rx ry rz"},
      {"lowerneck", "thorax", "0 1 0.1", 1.5, "rx ry rz"},
      {"upperneck", "lowerneck", "0 1 0", 1.5, "rx ry rz"},
      {"head", "upperneck", "0 1 0.1", 1.5, "rx ry rz"},
      {"lclavicle", "thorax", "1 0.2 0", 3.5, "ry rz"},
      {"lhumerus", "lclavicle", "1 0 0", 5.0, "rx ry rz"},
      {"lradius", "lhumerus", "1 0 0", 3.5, "rx"},
      {"lwrist", "lradius", "1 0 0", 1.7, "ry"},
      {"lhand", "lwrist", "1 0 0", 0.6, "rx rz"},
      {"lfingers", "lhand", "1 0 0", 0.5, "rx"},
      {"lthumb", "lwrist", "0.7 0 0.7", 0.7, "rx rz"},
      {"rclavicle", "thorax", "-1 0.2 0", 3.5, "ry rz"},
      {"rhumerus", "rclavicle", "-1 0 0", 5.0, "rx ry rz"},
      {"rradius", "rhumerus", "-1 0 0", 3.5, "rx"},
      {"rwrist", "rradius", "-1 0 0", 1.7, "ry"},
      {"rhand", "rwrist", "-1 0 0", 0.6, "rx rz"},
      {"rfingers", "rhand", "-1 0 0", 0.5, "rx"},
      {"rthumb", "rwrist", "-0.7 0 0.7", 0.7, "rx rz"},
  };
  std::string text =
      ":version 1.10\n:name fuzzbody\n:units\n  mass 1.0\n  length 0.45\n  angle deg\n"
      ":documentation\n  hand-written skeleton for the AMC fuzz target\n"
      ":root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n"
      ":bonedata\n";
  int id = 1;
  for (const Bone& b : kBones) {
    text += fmt::format("  begin\n    id {}\n    name {}\n    direction {}\n    length {}\n"
                        "    axis 0 0 {} XYZ\n",
                        id, b.name, b.direction, b.length, (id * 7) % 40 - 20);
    if (*b.dof != '\0') text += fmt::format("    dof {}\n", b.dof);
    text += "  end\n";
    ++id;
  }
  text += ":hierarchy\n  begin\n";
  // One line per parent, children in table order.
  std::vector<std::string> parents{"root"};
  for (const Bone& b : kBones) parents.emplace_back(b.name);
  for (const std::string& parent : parents) {
    std::string line;
    for (const Bone& b : kBones) {
      if (parent == b.parent) line += fmt::format(" {}", b.name);
    }
    if (!line.empty()) text += fmt::format("    {}{}\n", parent, line);
  }
  text += "  end\n";
  return text;
}

// Parsed once; a failure here is a bug in the ASF reader (or in the text above).
inline const AsfSkeleton& fuzz_asf() {
  static const AsfSkeleton skeleton = [] {
    auto parsed = parse_asf(fuzz_asf_text(), "fuzz-skeleton.asf");
    if (!parsed) {
      fmt::print(stderr, "the embedded fuzz skeleton does not parse: {}\n", parsed.error().describe());
      std::abort();
    }
    return std::move(parsed).value();
  }();
  return skeleton;
}

inline Problems run_amc(std::string_view text) {
  Problems problems;
  const AsfSkeleton& asf = fuzz_asf();
  auto motion = parse_amc(text, "fuzz.amc", asf);
  if (!motion) {
    check_error(motion.error(), "parse_amc", problems);
    return problems;
  }
  if (motion->frames <= 0 ||
      motion->values.size() != static_cast<std::size_t>(motion->frames) *
                                   static_cast<std::size_t>(motion->values_per_frame)) {
    problems.push_back(fmt::format("parse_amc: {} values for {} frames x {}", motion->values.size(),
                                   motion->frames, motion->values_per_frame));
    return problems;
  }
  auto clip = build_clip(asf, *motion);
  if (!clip) {
    check_error(clip.error(), "build_clip", problems);
    return problems;
  }
  check_clip(*clip, "build_clip", problems);
  if (problems.empty()) check_bvh_round_trip(*clip, "build_clip", problems);
  return problems;
}

// For the fuzz targets: print what went wrong and abort so libFuzzer keeps the input.
inline void abort_on(const Problems& problems) {
  if (problems.empty()) return;
  for (const std::string& p : problems) fmt::print(stderr, "fuzz contract violation: {}\n", p);
  std::abort();
}

// FBX, glTF and Collada (assimp): the first byte names the format ('F' .fbx, 'T'
// .gltf, 'B' .glb, 'D' .dae; any other byte picks one by its value), the rest is the
// file. Crashes inside assimp itself show up here too.
inline std::pair<std::string, std::string_view> assimp_input(std::string_view data) {
  static const char* const kNames[] = {"fuzz.fbx", "fuzz.gltf", "fuzz.glb", "fuzz.dae"};
  if (data.empty()) return {kNames[2], data};
  const char pick = data.front();
  const int which = pick == 'F' ? 0 : pick == 'T' ? 1 : pick == 'B' ? 2 : pick == 'D' ? 3
                                                                      : static_cast<unsigned char>(pick) % 4;
  return {kNames[which], data.substr(1)};
}

inline Problems run_assimp(std::string_view data) {
  Problems problems;
  const auto [name, bytes] = assimp_input(data);
  auto clip = parse_assimp(bytes, name);
  if (!clip) {
    check_error(clip.error(), "parse_assimp", problems);
    return problems;
  }
  check_clip(*clip, "parse_assimp", problems);
  if (problems.empty()) check_bvh_round_trip(*clip, "parse_assimp", problems);
  return problems;
}

}  // namespace ps::fuzz
