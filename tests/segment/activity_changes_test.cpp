// Segmentation against changes of activity labelled by hand in five staged CMU
// exercise trials (data/activity_changes.tsv says how they were labelled): each label
// is recalled by at most one cut within a second of it, and each cut is precise when
// it recalls a label. Prints every trial's cuts, labels and figures.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "core/file.hpp"
#include "core/text.hpp"
#include "segment/segment.hpp"
#include "support/cmu_clip.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

constexpr double kTolerance_s = 1.0;
constexpr double kMinRecall = 0.85;  // measured 0.89 (24 of 27)
constexpr double kMinPrecision = 0.65;  // measured 0.73 (33 cuts)

// trial -> change times in seconds, in file order.
std::map<std::string, std::vector<double>> read_labels() {
  std::map<std::string, std::vector<double>> labels;
  auto text = read_file(test::source_dir() / "tests/segment/data/activity_changes.tsv");
  EXPECT_TRUE(text) << text.error().describe();
  if (!text) return labels;
  std::size_t begin = 0;
  while (begin < text->size()) {
    std::size_t end = text->find('\n', begin);
    if (end == std::string::npos) end = text->size();
    const std::string line = text->substr(begin, end - begin);
    begin = end + 1;
    if (line.empty() || line[0] == '#') continue;
    const auto tab = line.find('\t');
    const auto second = line.find('\t', tab + 1);
    EXPECT_NE(tab, std::string::npos) << line;
    if (tab == std::string::npos) continue;
    labels[line.substr(0, tab)].push_back(std::stod(line.substr(tab + 1, second - tab - 1)));
  }
  return labels;
}

struct Score {
  int labels = 0, cuts = 0, recalled = 0;
};

// Greedy one-to-one matching in time order: a label takes the nearest free cut within
// the tolerance.
Score score(const std::vector<double>& labels, const std::vector<double>& cuts) {
  Score s;
  s.labels = static_cast<int>(labels.size());
  s.cuts = static_cast<int>(cuts.size());
  std::vector<char> used(cuts.size(), 0);
  for (const double label : labels) {
    int best = -1;
    for (std::size_t c = 0; c < cuts.size(); ++c) {
      if (used[c] || std::abs(cuts[c] - label) > kTolerance_s) continue;
      if (best < 0 || std::abs(cuts[c] - label) < std::abs(cuts[static_cast<std::size_t>(best)] - label)) {
        best = static_cast<int>(c);
      }
    }
    if (best >= 0) used[static_cast<std::size_t>(best)] = 1, ++s.recalled;
  }
  return s;
}

TEST(ActivityChanges, CutsRecallTheLabelledChanges) {
  const auto labels = read_labels();
  ASSERT_EQ(labels.size(), 5u);
  Score total;
  for (const auto& [trial, changes] : labels) {
    const Clip clip = test::load_cmu("asf-amc/" + trial.substr(0, 2) + "/" + trial + ".amc");
    ASSERT_GT(clip.frames, 0) << trial;
    auto segments = segment_clip(clip);
    ASSERT_TRUE(segments) << segments.error().describe();
    std::vector<double> cuts;
    for (std::size_t i = 1; i < segments->size(); ++i) cuts.push_back((*segments)[i].start_frame / clip.fps);
    const Score s = score(changes, cuts);
    std::string shown, wanted;
    for (const double c : cuts) shown += fmt::format(" {:.1f}", c);
    for (const double c : changes) wanted += fmt::format(" {:.1f}", c);
    std::printf("%s: %d of %d changes recalled by %d cuts\n  labels%s\n  cuts  %s\n", trial.c_str(), s.recalled,
                s.labels, s.cuts, wanted.c_str(), shown.c_str());
    total.labels += s.labels;
    total.cuts += s.cuts;
    total.recalled += s.recalled;
  }
  const double recall = static_cast<double>(total.recalled) / total.labels;
  const double precision = total.cuts > 0 ? static_cast<double>(total.recalled) / total.cuts : 0.0;
  std::printf("recall %.2f (%d of %d), precision %.2f (%d cuts)\n", recall, total.recalled, total.labels,
              precision, total.cuts);
  EXPECT_EQ(total.labels, 27);
  EXPECT_GE(recall, kMinRecall);
  EXPECT_GE(precision, kMinPrecision);
}

}  // namespace
}  // namespace ps
