// Per-behaviour descriptions on real data: two staged CMU exercise trials imported
// with labelled spans (tests/app/data/activities.tsv), then re-labelled without
// re-importing.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "app/import.hpp"
#include "support/scratch_dir.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

class BehaviorDescriptions : public ::testing::Test {
 protected:
  void SetUp() override {
    settings_.inputs = {test::cmu("asf-amc/13/13_30.amc"), test::cmu("asf-amc/14/14_06.amc")};
    settings_.db = dir_ / "index.db";
    settings_.descriptions = test::source_dir() / "tests/app/data/activities.tsv";
  }

  std::vector<BehaviorEntry> behaviors() const {
    auto index = Index::open(settings_.db, false);
    EXPECT_TRUE(index) << index.error().describe();
    auto list = index->behaviors();
    EXPECT_TRUE(list) << list.error().describe();
    return *list;
  }
  // The behaviour of trial `stem` whose span holds second t.
  static const BehaviorEntry* at(const std::vector<BehaviorEntry>& list, const std::string& stem, double t) {
    for (const BehaviorEntry& b : list) {
      if (std::filesystem::path(b.clip).stem() == stem && b.start_frame / b.fps <= t && t < b.end_frame / b.fps) return &b;
    }
    return nullptr;
  }

  test::ScratchDir scratch_{"behavior_descriptions"};
  const std::filesystem::path dir_ = scratch_.path();
  ImportSettings settings_;
};

TEST_F(BehaviorDescriptions, EachBehaviourShowsTheActivityItCovers) {
  const auto report = run_import(settings_, nullptr);
  ASSERT_TRUE(report) << report.error().describe();
  ASSERT_EQ(report->imported, 2);
  const auto list = behaviors();
  ASSERT_GE(list.size(), 8U);
  // The middle of each labelled activity: its behaviour names it first.
  const std::vector<std::tuple<std::string, double, std::string>> expected{
      {"13_30", 14.0, "squats"}, {"13_30", 18.5, "jog in place"}, {"14_06", 6.0, "jog in place"},
      {"14_06", 11.0, "squats"}, {"14_06", 32.0, "slow twists, arms out"}};
  for (const auto& [stem, t, label] : expected) {
    const BehaviorEntry* b = at(list, stem, t);
    ASSERT_NE(b, nullptr) << stem << " at " << t << " s";
    EXPECT_NE(b->description.find(label), std::string::npos) << stem << " at " << t << " s: " << b->description;
    EXPECT_NE(b->description, b->trial_description);
  }
  // The trial keeps CMU's line; 14_06 has none in the file, so it lists its labels.
  EXPECT_EQ(at(list, "13_30", 14.0)->trial_description, "jumping jacks, side twists, squats, jog");
  EXPECT_EQ(at(list, "14_06", 6.0)->trial_description.rfind("jumping jacks, jog in place, squats", 0), 0U);
  // Fewer words than the trial's: most behaviours name one or two activities.
  int short_ones = 0;
  for (const BehaviorEntry& b : list) {
    const auto commas = std::count(b.description.begin(), b.description.end(), ',');
    short_ones += commas <= 2;
  }
  EXPECT_GE(short_ones, static_cast<int>(list.size()) * 3 / 4);
}

TEST_F(BehaviorDescriptions, NewLabelsReachClipsAlreadyImported) {
  const auto plain = settings_.descriptions;
  settings_.descriptions = test::cmu("index.tsv");
  const auto first = run_import(settings_, nullptr);
  ASSERT_TRUE(first) << first.error().describe();
  const auto before = behaviors();
  for (const BehaviorEntry& b : before) EXPECT_EQ(b.description, b.trial_description) << b.clip;

  settings_.descriptions = plain;
  const auto second = run_import(settings_, nullptr);
  ASSERT_TRUE(second) << second.error().describe();
  EXPECT_EQ(second->skipped, 2);  // the motion is not read again
  EXPECT_EQ(second->redescribed, 2);
  const auto after = behaviors();
  ASSERT_EQ(after.size(), before.size());
  EXPECT_NE(at(after, "14_06", 11.0)->description.find("squats"), std::string::npos);
  EXPECT_EQ(at(after, "14_06", 11.0)->id, at(before, "14_06", 11.0)->id);

  const auto again = run_import(settings_, nullptr);  // nothing left to change
  ASSERT_TRUE(again) << again.error().describe();
  EXPECT_EQ(again->redescribed, 0);
}

TEST_F(BehaviorDescriptions, ABadLabelFileStopsTheImportBeforeAnythingIsWritten) {
  const auto file = dir_ / "bad.tsv";
  std::ofstream(file) << "14_06\t0-3.6\tjumping jacks\n14_06\t9-8.5\tsquats\n";
  settings_.descriptions = file;
  const auto report = run_import(settings_, nullptr);
  ASSERT_FALSE(report);
  EXPECT_EQ(report.error().line, 2);
  EXPECT_EQ(report.error().file, file.string());
  EXPECT_FALSE(std::filesystem::exists(settings_.db));
}

}  // namespace
}  // namespace ps
