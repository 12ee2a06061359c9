// Settings checks and the clip-level entry point of segment.hpp: which matrix a clip
// is segmented on and the windows in frames at the clip's rate.
#include <algorithm>
#include <cmath>

#include "segment/segment.hpp"

namespace ps {
namespace {

bool in_range(double value, double low, double high) {
  return std::isfinite(value) && value >= low && value <= high;
}

int frames_for(double seconds, double fps) {
  const double frames = std::round(seconds * fps);
  return frames < 1.0 ? 1 : frames > 1e8 ? 100000000 : static_cast<int>(frames);
}

Status check_common(double variance_kept, double peak_ratio, double peak_threshold, double min_variance) {
  if (!(std::isfinite(variance_kept) && variance_kept > 0.0 && variance_kept <= 1.0)) {
    return make_error(ErrorKind::usage, "segment variance share {} is not in (0, 1]",
                      variance_kept);
  }
  if (!(peak_ratio == 0.0 || (std::isfinite(peak_ratio) && peak_ratio > 1.0 && peak_ratio <= 1000.0))) {
    return make_error(ErrorKind::usage, "segment peak ratio {} is not 0 (use the threshold) or above 1 (at most 1000)",
                      peak_ratio);
  }
  if (!(std::isfinite(peak_threshold) && peak_threshold > 0.0)) {
    return make_error(ErrorKind::usage, "segment peak threshold {} is not positive",
                      peak_threshold);
  }
  if (!(std::isfinite(min_variance) && min_variance > 0.0)) {
    return make_error(ErrorKind::usage, "segment minimum variance {} is not positive",
                      min_variance);
  }
  return ok();
}

// Quaternions of the joints that rotate (not the root, whose heading is arbitrary, and
// not end sites or joints at the identity throughout), each flipped to the hemisphere
// of the previous frame's so that q and -q do not look like a jump.
SegmentInput quaternion_input(const Clip& clip) {
  const int joints = clip.joint_count();
  std::vector<int> rotating;
  for (int j = 1; j < joints; ++j) {
    if (clip.skeleton->is_end_site(j)) continue;
    for (int f = 0; f < clip.frames; ++f) {
      if (!clip.frame_rotations(f)[static_cast<std::size_t>(j)].coeffs().isApprox(
              Quat::Identity().coeffs(), 1e-12)) {
        rotating.push_back(j);
        break;
      }
    }
  }
  SegmentInput out(clip.frames, 4 * static_cast<Eigen::Index>(rotating.size()));
  std::vector<Eigen::Vector4d> previous(rotating.size(), Quat::Identity().coeffs());
  for (int f = 0; f < clip.frames; ++f) {
    const auto rotations = clip.frame_rotations(f);
    for (std::size_t k = 0; k < rotating.size(); ++k) {
      Eigen::Vector4d q = rotations[static_cast<std::size_t>(rotating[k])].coeffs();
      if (q.dot(previous[k]) < 0.0) q = -q;
      previous[k] = q;
      out.block<1, 4>(f, static_cast<Eigen::Index>(4 * k)) = q.cast<float>().transpose();
    }
  }
  return out;
}

}  // namespace

Status SegmentSettings::validate() const {
  if (representation != SegmentRepresentation::body_features &&
      representation != SegmentRepresentation::joint_quaternions) {
    return make_error(ErrorKind::usage, "unknown segment representation");
  }
  const struct {
    const char* name;
    double value;
  } windows[] = {{"model window", model_window_s}, {"test window", test_window_s},
                 {"step", step_s}};
  for (const auto& window : windows) {
    if (!in_range(window.value, 1e-3, 60.0)) {
      return make_error(ErrorKind::usage, "segment {} of {} s is not between 1 ms and 60 s",
                        window.name, window.value);
    }
  }
  if (step_s > model_window_s || step_s > test_window_s) {
    return make_error(ErrorKind::usage, "segment step of {} s is longer than its windows",
                      step_s);
  }
  return check_common(variance_kept, peak_ratio, peak_threshold, min_variance);
}

PpcaWindows PpcaWindows::from(const SegmentSettings& settings, double fps) {
  PpcaWindows windows;
  windows.model_frames = std::max(2, frames_for(settings.model_window_s, fps));
  windows.test_frames = frames_for(settings.test_window_s, fps);
  windows.step_frames = frames_for(settings.step_s, fps);
  windows.variance_kept = settings.variance_kept;
  windows.peak_ratio = settings.peak_ratio;
  windows.peak_threshold = settings.peak_threshold;
  windows.min_variance = settings.min_variance;
  return windows;
}

Status PpcaWindows::validate() const {
  if (model_frames < 2 || test_frames < 1 || step_frames < 1) {
    return make_error(ErrorKind::usage,
                      "segment windows of {}, {} and step {} frames are too small (need a model "
                      "of 2 frames, a test of 1 and a step of 1)",
                      model_frames, test_frames, step_frames);
  }
  constexpr int kLimit = 100000000;
  if (model_frames > kLimit || test_frames > kLimit || step_frames > kLimit) {
    return make_error(ErrorKind::usage, "segment windows of more than {} frames", kLimit);
  }
  return check_common(variance_kept, peak_ratio, peak_threshold, min_variance);
}

Expected<SegmentInput> segment_input(const Clip& clip, SegmentRepresentation representation,
                                     const JointMapping* mapping) {
  if (auto valid = clip.validate(); !valid) return valid.take_error();
  if (representation == SegmentRepresentation::joint_quaternions) return quaternion_input(clip);
  auto extractor = FeatureExtractor::create(clip.skeleton, mapping);
  if (!extractor) return extractor.take_error();
  return extractor->run(clip);
}

Expected<std::vector<Segment>> segment_clip(const Clip& clip, const SegmentSettings& settings,
                                            const JointMapping* mapping) {
  if (auto valid = settings.validate(); !valid) return valid.take_error();
  auto input = segment_input(clip, settings.representation, mapping);
  if (!input) return input.take_error();
  auto segments = segment_features(*input, PpcaWindows::from(settings, clip.fps));
  if (!segments) {
    Error error = segments.take_error();
    if (error.file.empty()) error.file = clip.source;
    return error;
  }
  return segments;
}

}  // namespace ps
