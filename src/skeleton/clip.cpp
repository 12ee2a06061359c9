#include "skeleton/clip.hpp"

#include <cmath>

namespace ps {

Status Clip::validate() const {
  if (!skeleton) return make_error(ErrorKind::internal, "clip has no skeleton");
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    return make_error(ErrorKind::bad_input, "clip frame rate {} is not positive", fps);
  }
  if (frames < 0) return make_error(ErrorKind::internal, "negative frame count");
  if (translated_joints.empty() || translated_joints.front() != 0) {
    return make_error(ErrorKind::internal, "clip does not translate its root");
  }
  for (std::size_t i = 1; i < translated_joints.size(); ++i) {
    if (translated_joints[i] <= translated_joints[i - 1] ||
        translated_joints[i] >= skeleton->size()) {
      return make_error(ErrorKind::internal, "translated joints out of order");
    }
  }
  if (rotations.size() != static_cast<std::size_t>(frames) * skeleton->size() ||
      translations.size() != static_cast<std::size_t>(frames) * translated_joints.size()) {
    return make_error(ErrorKind::internal, "clip arrays do not match its frame count");
  }
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    if (!rotations[i].coeffs().allFinite()) {
      return make_error(ErrorKind::bad_input, "frame {}: a joint rotation is not a finite rotation",
                        i / static_cast<std::size_t>(skeleton->size()));
    }
  }
  for (std::size_t i = 0; i < translations.size(); ++i) {
    if (!translations[i].allFinite() || translations[i].cwiseAbs().maxCoeff() > kMaxLength_m) {
      return make_error(ErrorKind::bad_input,
                        "frame {}: a joint translation is implausible (over {} m)",
                        i / translated_joints.size(), kMaxLength_m);
    }
  }
  return ok();
}

Expected<Clip> slice(const Clip& clip, int start, int end) {
  if (start < 0 || end > clip.frames || start >= end) {
    return make_error(ErrorKind::usage, "frame range {}:{} is outside the clip's {} frames",
                      start, end, clip.frames);
  }
  Clip out = clip;
  const auto joints = static_cast<std::size_t>(clip.joint_count());
  const auto moved = clip.translated_joints.size();
  out.frames = end - start;
  out.rotations.assign(clip.rotations.begin() + static_cast<std::ptrdiff_t>(start * joints),
                       clip.rotations.begin() + static_cast<std::ptrdiff_t>(end * joints));
  out.translations.assign(clip.translations.begin() + static_cast<std::ptrdiff_t>(start * moved),
                          clip.translations.begin() + static_cast<std::ptrdiff_t>(end * moved));
  return out;
}

}  // namespace ps
