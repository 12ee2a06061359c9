// Options shared by the motion file readers.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace ps {

struct ReadOptions {
  // The ASF skeleton for an AMC file. Unset: the .asf in the AMC's folder whose
  // name is the longest prefix of the AMC's name (14_01.amc -> 14.asf).
  std::optional<std::filesystem::path> asf_path;
  // Metres per BVH length unit. Unset: guessed from the rest pose's extent along its
  // longest axis (its height, for a rig standing at rest), which
  // tells centimetres, metres, inches and millimetres apart (see guess_bvh_unit_m).
  std::optional<double> bvh_unit_m;
  // Which animation of an FBX, glTF or Collada file: its name, or its 0-based number.
  // Unset: the path's "#N" suffix if it has one (import stores clips of files with
  // several animations as FILE#N), else the first animation.
  std::optional<std::string> animation;
};

}  // namespace ps
