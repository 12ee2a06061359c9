#include "app/positions_query.hpp"

namespace ps {

Expected<FeatureMatrix> positions_query_features(const LoadedIndex& index, const JointPositions& rig,
                                                 const Vec3& up, const JointMapping* mapping) {
  if (auto valid = validate_positions(rig); !valid) return valid.take_error();
  const double seconds = rig.frames / rig.fps;  // as Clip::duration_s
  if (rig.frames < 2 || seconds < kMinQuerySeconds) {
    return file_error(ErrorKind::usage, rig.source, "the positions last {:.3f} s; a query needs at least {} s",
                      seconds, kMinQuerySeconds);
  }
  if (!(seconds <= kMaxQuerySeconds)) {
    return file_error(ErrorKind::usage, rig.source,
                      "the positions last {:.1f} s; a query may last at most {:.0f} s (give a shorter span)",
                      seconds, kMaxQuerySeconds);
  }
  auto resampled = resample_positions(rig, index.feature_fps);
  if (!resampled) return resampled.take_error();
  return positions_features(*resampled, up, mapping);
}

}  // namespace ps
