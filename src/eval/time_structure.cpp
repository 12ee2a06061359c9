#include "eval/time_structure.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace ps {
namespace {

// How long a jump from one part to another takes.
constexpr double kJumpS = 0.25;

struct Span {
  double from_s, to_s;
  bool blend;
};

// The order of the target's parts, with jumps between them.
std::vector<Span> reordered(double length, Reorder reorder, SeededRandom& random) {
  switch (reorder) {
    case Reorder::none:
      break;
    case Reorder::repeat: {
      // A part of 20 to 40% is played twice: up to its end, back to its start, on.
      const double part = random.uniform(0.2, 0.4) * length;
      const double a = random.uniform(0.05 * length, 0.95 * length - part);
      const double b = a + part;
      return {{0, b, false}, {b, a, true}, {a, b, false}, {b, length, false}};
    }
    case Reorder::skip: {
      // A part of 15 to 30% inside the target is left out.
      const double part = random.uniform(0.15, 0.3) * length;
      const double a = random.uniform(0.1 * length, 0.9 * length - part);
      return {{0, a, false}, {a, a + part, true}, {a + part, length, false}};
    }
    case Reorder::swap: {
      // The second half first.
      const double middle = random.uniform(0.4, 0.6) * length;
      return {{middle, length, false}, {length, 0, true}, {0, middle, false}};
    }
  }
  return {{0, length, false}};
}

}  // namespace

std::string_view reorder_name(Reorder reorder) {
  static constexpr std::array<std::string_view, 4> names = {"none", "repeat", "skip", "swap"};
  return names[static_cast<std::size_t>(reorder)];
}

Status TimingSettings::validate() const {
  auto fail = [](const char* what) { return make_error(ErrorKind::usage, "timing setting {}", what); };
  if (!(reorder_probability >= 0 && reorder_probability <= 1)) return fail("reorder_probability must lie in [0, 1]");
  if (max_holds < 0 || max_holds > 10 || max_false_starts < 0 || max_false_starts > 10) {
    return fail("max_holds and max_false_starts must lie in [0, 10]");
  }
  if (!(hold_max_s >= 0.2 && hold_max_s <= 5)) return fail("hold_max_s must lie in [0.2, 5]");
  if (!(speed_min > 0.1 && speed_min <= speed_max && speed_max <= 10)) {
    return fail("speeds must lie in (0.1, 10], min <= max");
  }
  return ok();
}

double TimeStructure::duration_s() const {
  double sum = 0;
  for (const auto& p : pieces) sum += p.duration_s;
  return sum;
}

TimeSample TimeStructure::at(double u) const {
  if (pieces.empty()) return {};
  double start = 0;
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const TimePiece& p = pieces[i];
    if (u < start + p.duration_s || i + 1 == pieces.size()) {
      const double f = std::clamp((u - start) / p.duration_s, 0.0, 1.0);
      if (p.blend) return {p.from_s, p.to_s, f};
      const double t = p.from_s + f * (p.to_s - p.from_s);
      return {t, t, 0};
    }
    start += p.duration_s;
  }
  return {};
}

TimeStructure make_time_structure(double length_s, const TimingSettings& settings, SeededRandom& random) {
  TimeStructure out;
  if (random.uniform() < settings.reorder_probability) {
    out.reorder = static_cast<Reorder>(1 + std::min(2, static_cast<int>(3 * random.uniform())));
  }
  const std::vector<Span> spans = reordered(length_s, out.reorder, random);

  // Holds and false starts at random points of the played (not jumped) motion.
  struct Event {
    double at;  // played target seconds before it
    bool hold;
  };
  double played = 0;
  for (const auto& s : spans) played += s.blend ? 0.0 : std::abs(s.to_s - s.from_s);
  std::vector<Event> events;
  const int holds = static_cast<int>(random.uniform() * (settings.max_holds + 1));
  const int false_starts = static_cast<int>(random.uniform() * (settings.max_false_starts + 1));
  for (int k = 0; k < holds + false_starts; ++k) events.push_back({random.uniform(0.05, 0.95) * played, k < holds});
  std::sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.at < b.at; });

  auto play = [&](double from, double to) {
    if (std::abs(to - from) < 1e-6) return;
    const double speed = random.uniform(settings.speed_min, settings.speed_max);
    out.pieces.push_back({from, to, std::abs(to - from) / speed, false});
  };
  double before = 0;  // played seconds before the current span
  std::size_t next = 0;
  for (const auto& s : spans) {
    if (s.blend) {
      out.pieces.push_back({s.from_s, s.to_s, kJumpS, true});
      continue;
    }
    const double length = std::abs(s.to_s - s.from_s);
    const double direction = s.to_s >= s.from_s ? 1.0 : -1.0;
    double from = s.from_s;
    while (next < events.size() && events[next].at <= before + length) {
      const double cut = s.from_s + direction * (events[next].at - before);
      play(from, cut);
      from = cut;
      if (events[next].hold) {
        out.pieces.push_back({cut, cut, random.uniform(0.2, settings.hold_max_s), false});
        ++out.holds;
      } else {
        // Begun, taken back, begun again: up to 0.5 s of the motion, within the span.
        const double reach = std::min(random.uniform(0.2, 0.5), std::abs(s.to_s - cut));
        if (reach > 0.05) {
          play(cut, cut + direction * reach);
          play(cut + direction * reach, cut);
          ++out.false_starts;
        }
      }
      ++next;
    }
    play(from, s.to_s);
    before += length;
  }
  if (out.pieces.empty()) out.pieces.push_back({0, length_s, std::max(length_s, 1e-3), false});
  return out;
}

}  // namespace ps
