#include "features/resample.hpp"

#include <cmath>

namespace ps {

std::int64_t resampled_frame_count(int source_frames, double source_fps, double fps) {
  if (source_frames <= 0) return 0;
  if (source_frames == 1) return 1;
  const double span_s = (source_frames - 1) / source_fps;
  // The small tolerance keeps an exact multiple (e.g. 120 -> 30 fps) from losing its
  // last frame to rounding.
  const double count = std::floor(span_s * fps + 1e-6) + 1.0;
  // Checked in double: an infinite or huge count must not be converted to an integer.
  if (!(count <= static_cast<double>(kMaxResampledFrames))) return kMaxResampledFrames + 1;
  return static_cast<std::int64_t>(count);
}

Expected<Clip> resample(const Clip& clip, double fps) {
  if (!(fps > 0.0) || !std::isfinite(fps) || fps > 10000.0) {
    return make_error(ErrorKind::usage, "frame rate must be between 0 and 10000, got {}", fps);
  }
  if (!(clip.fps > 0.0) || !std::isfinite(clip.fps)) {
    return file_error(ErrorKind::bad_input, clip.source, "clip frame rate {} is not a positive number",
                      clip.fps);
  }
  const std::int64_t count = resampled_frame_count(clip.frames, clip.fps, fps);
  const auto joints = static_cast<std::size_t>(clip.joint_count());
  const auto moved = clip.translated_joints.size();
  const auto per_frame = static_cast<std::int64_t>(joints + moved);
  if (count > kMaxResampledFrames || count * per_frame > kMaxResampledSamples) {
    return file_error(ErrorKind::bad_input, clip.source,
                      "{} frames at {:g} fps ({:g} s) resampled to {:g} fps would be more than "
                      "{} frames or {} joint samples",
                      clip.frames, clip.fps, clip.duration_s(), fps, kMaxResampledFrames,
                      kMaxResampledSamples);
  }
  const int frames = static_cast<int>(count);
  Clip out = clip;
  out.fps = fps;
  out.frames = frames;
  out.rotations.resize(static_cast<std::size_t>(frames) * joints);
  out.translations.resize(static_cast<std::size_t>(frames) * moved);
  for (int k = 0; k < frames; ++k) {
    const double source = k * clip.fps / fps;
    int i = static_cast<int>(std::floor(source));
    double t = source - i;
    if (i >= clip.frames - 1) {
      i = clip.frames - 1;
      t = 0.0;
    }
    const int i1 = std::min(i + 1, clip.frames - 1);
    const auto a = clip.frame_rotations(i);
    const auto b = clip.frame_rotations(i1);
    Quat* dst = out.rotations.data() + static_cast<std::size_t>(k) * joints;
    for (std::size_t j = 0; j < joints; ++j) dst[j] = t == 0.0 ? a[j] : a[j].slerp(t, b[j]);
    const auto ta = clip.frame_translations(i);
    const auto tb = clip.frame_translations(i1);
    Vec3* tdst = out.translations.data() + static_cast<std::size_t>(k) * moved;
    for (std::size_t j = 0; j < moved; ++j) tdst[j] = (1.0 - t) * ta[j] + t * tb[j];
  }
  return out;
}

}  // namespace ps
