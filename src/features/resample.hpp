// Resampling a clip to another frame rate: rotations by spherical linear
// interpolation of the local quaternions (never component-wise Euler), translations
// linearly.
#pragma once

#include <cstdint>

#include "core/error.hpp"
#include "skeleton/clip.hpp"

namespace ps {

// The most frames, and joint samples (frames x (joints + translated joints)), one
// resample() may produce: about 270 MB of quaternions. A clip whose rate and length
// would give more (e.g. a file declaring a huge frame time) is refused, not allocated.
constexpr std::int64_t kMaxResampledFrames = 1'000'000;
constexpr std::int64_t kMaxResampledSamples = std::int64_t{1} << 23;

// Output frame k samples the source at time k / fps, for every k with
// k / fps <= (frames - 1) / clip.fps, so the first and last source frames are kept
// in time and the output covers the same span. fps must be positive and finite
// (usage error otherwise); a result over the limits above is a bad_input error.
Expected<Clip> resample(const Clip& clip, double fps);

// Number of frames resample() produces, saturated at kMaxResampledFrames + 1 (also
// when the source rate or the span is not finite).
std::int64_t resampled_frame_count(int source_frames, double source_fps, double fps);

}  // namespace ps
