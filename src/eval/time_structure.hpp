// The time structure of a performance: which moment of the target the puppeteer shows
// at each moment of the take. People did not keep a motion's order (the paper,
// section 5: subjects repeated, skipped and reordered parts); they also held poses,
// paused and made false starts, and went unevenly fast. A structure is a list of
// pieces, each playing a span of the target's time (forwards, backwards, or not at
// all for a hold) over its own duration, one after another.
#pragma once

#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "eval/measure.hpp"

namespace ps {

// How the order of the target's parts is changed.
enum class Reorder : int { none = 0, repeat, skip, swap };
std::string_view reorder_name(Reorder reorder);

struct TimePiece {
  double from_s = 0, to_s = 0;  // target time at the piece's start and end (equal: a hold)
  double duration_s = 0;        // > 0
  // A jump to another part: the puppeteer moves straight from the pose at from_s to
  // the one at to_s (blending poses) instead of playing the motion in between.
  bool blend = false;
};

// What to show at one moment: the target's pose at a_s, blended towards its pose at
// b_s by mix (0 outside jumps).
struct TimeSample {
  double a_s = 0, b_s = 0, mix = 0;
};

struct TimeStructure {
  std::vector<TimePiece> pieces;
  Reorder reorder = Reorder::none;
  int holds = 0, false_starts = 0;

  double duration_s() const;
  // What is shown at performance time u (clamped to [0, duration_s()]).
  TimeSample at(double u) const;
};

struct TimingSettings {
  // Probability that one part is repeated, skipped or the halves swapped (each equally
  // likely among the three).
  double reorder_probability = 0;
  // Poses held (pauses), each 0.2 s to hold_max_s, and false starts (a movement
  // begun, taken back, begun again): at most this many of each per take.
  int max_holds = 1;
  double hold_max_s = 0.5;
  int max_false_starts = 0;
  // Each piece is played at a speed drawn in this range (uneven within the take).
  double speed_min = 0.8, speed_max = 1.25;

  Status validate() const;
};

// A structure for a target lasting length_s (> 0) seconds.
TimeStructure make_time_structure(double length_s, const TimingSettings& settings, SeededRandom& random);

}  // namespace ps
