// The puppet take a behaviour's own motion makes, undistorted: its frames of its clip
// through take_from_human_clip. The app tests query with it.
#pragma once

#include "index/index.hpp"
#include "io/motion_file.hpp"
#include "puppet/retarget.hpp"
#include "skeleton/clip.hpp"

namespace ps::test {

inline Expected<Take> take_of(const BehaviorEntry& behaviour) {
  auto clip = read_motion(behaviour.clip);
  if (!clip) return clip.take_error();
  auto part = slice(*clip, behaviour.start_frame, behaviour.end_frame);
  if (!part) return part.take_error();
  return take_from_human_clip(*part);
}

}  // namespace ps::test
