// Description files (import --descriptions): what each trial, and where the labels
// exist each part of a trial, shows. Two kinds of line, tab-separated:
//   trial<TAB>description[<TAB>anything]     the whole trial (CMU's index.tsv)
//   trial<TAB>FROM-TO<TAB>description         seconds FROM to TO of the trial
// A behaviour cut from a trial takes the labels of the spans it mostly covers, so
// that a card says "squats" rather than the trial's "jumping jacks, jog, squats".
// "trial" is a file's stem; "stem#N" addresses animation N of a file with several.
#pragma once

#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/error.hpp"

namespace ps {

struct SpanDescription {
  double from_s = 0;
  double to_s = 0;
  std::string text;
};

struct Descriptions {
  std::map<std::string, std::string> trials;
  std::map<std::string, std::vector<SpanDescription>> spans;  // by trial, in file order
  bool empty() const { return trials.empty() && spans.empty(); }
  bool covers(const std::string& trial) const { return trials.count(trial) > 0 || spans.count(trial) > 0; }
};

Expected<Descriptions> read_descriptions(const std::filesystem::path& path);
// Every line must be UTF-8 without control bytes (tabs apart), and a span must run
// forwards from 0 or later; else a bad_input error names its line and column
// (descriptions end up in JSON output).
Expected<Descriptions> parse_descriptions(std::string_view text, const std::string& file_name);

// What a clip and its behaviours show.
struct ClipDescription {
  bool found = false;                 // the file describes this clip
  std::string clip;                   // the trial's line, else its spans' labels in order
  std::vector<std::string> behaviors; // one per span given; the clip's where no label covers it
};

// `stored_path` is the clip's path in the index ("FILE" or "FILE#N"); behaviours'
// spans are in seconds of the clip. Labels chosen for a behaviour: those covering at
// least a quarter of it or lying mostly inside it, else the one overlapping it most.
ClipDescription describe_clip(const Descriptions& descriptions, const std::string& stored_path,
                              std::span<const std::pair<double, double>> behavior_spans_s);

// A take's own name as a description: what follows Blender's "Object|" prefix, and
// nothing for an exporter's default ("Take 001", "mixamo.com", "Action", "Animation").
std::string take_description(std::string_view take_name);

}  // namespace ps
