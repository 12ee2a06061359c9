// Description files (import --descriptions): trial<TAB>description lines, labelled
// spans of trials (trial<TAB>FROM-TO<TAB>description), UTF-8 only; and which label
// each behaviour takes.
#include <gtest/gtest.h>

#include "app/descriptions.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

TEST(Descriptions, ReadsTrialsSkippingHeaderCommentsAndThirdColumn) {
  const auto read = parse_descriptions("\xEF\xBB\xBFtrial\tdescription\n# note\n\n09_03\trun\tsubject 9\r\n"
                                       "14_06\tjumping jacks, \xC3\xA9tirements\n",
                                       "d.tsv");
  ASSERT_TRUE(read) << read.error().describe();
  EXPECT_EQ(read->trials.size(), 2U);
  EXPECT_TRUE(read->spans.empty());
  EXPECT_EQ(read->trials.at("09_03"), "run");
  EXPECT_EQ(read->trials.at("14_06"), "jumping jacks, \xC3\xA9tirements");
}

// A Latin-1 line once reached the index and aborted every JSON output; it is now
// refused with its line and column (no guessing at the encoding).
TEST(Descriptions, RejectsTextThatIsNotUtf8OrHoldsControlBytes) {
  const auto latin1 = parse_descriptions("09_03\trun\n14_06\t\xE9tirements\n", "d.tsv");
  ASSERT_FALSE(latin1);
  EXPECT_EQ(latin1.error().kind, ErrorKind::bad_input);
  EXPECT_EQ(latin1.error().describe(), "d.tsv:2:7: byte 0xE9 is not UTF-8 (save the file as UTF-8)");
  const auto control = parse_descriptions("09_03\tr\x01un\n", "d.tsv");
  ASSERT_FALSE(control);
  EXPECT_EQ(control.error().line, 1);
  EXPECT_EQ(control.error().column, 8);
  const auto no_tab = parse_descriptions("09_03 run\n", "d.tsv");
  ASSERT_FALSE(no_tab);
  EXPECT_NE(no_tab.error().message.find("trial<TAB>description"), std::string::npos);
}

TEST(Descriptions, CmuIndexReads) {
  const auto read = read_descriptions(test::cmu("index.tsv"));
  ASSERT_TRUE(read) << read.error().describe();
  EXPECT_EQ(read->trials.at("02_01"), "walk");
  EXPECT_TRUE(read->spans.empty());  // no line of CMU's index looks like a span
}

TEST(Descriptions, ReadsLabelledSpansBesideTrialLines) {
  const auto read = parse_descriptions("14_06\tjumping jacks, jog\n14_06\t0-3.6\tjumping jacks\n"
                                       "14_06\t3.6s \xE2\x80\x93 8.5s\t jog in place \tnote\n"
                                       "09_03\twalk - turn\tsubject 9\n",
                                       "d.tsv");
  ASSERT_TRUE(read) << read.error().describe();
  EXPECT_EQ(read->trials.at("14_06"), "jumping jacks, jog");
  EXPECT_EQ(read->trials.at("09_03"), "walk - turn");  // a dash in words is no span
  ASSERT_EQ(read->spans.at("14_06").size(), 2U);
  EXPECT_DOUBLE_EQ(read->spans.at("14_06")[1].from_s, 3.6);
  EXPECT_DOUBLE_EQ(read->spans.at("14_06")[1].to_s, 8.5);
  EXPECT_EQ(read->spans.at("14_06")[1].text, "jog in place");  // a fourth column is ignored, tab and all
}

TEST(Descriptions, RefusesSpansThatRunBackwardsOrSayNothing) {
  const auto backwards = parse_descriptions("14_06\t0-3\tjacks\n14_06\t8.5-3.6\tjog\n", "d.tsv");
  ASSERT_FALSE(backwards);
  EXPECT_EQ(backwards.error().describe(),
            "d.tsv:2:7: the span 8.5-3.6 s must start at 0 or later and end after it");
  const auto empty = parse_descriptions("14_06\t0-3\t  \n", "d.tsv");
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().line, 1);
  EXPECT_NE(empty.error().message.find("has no description"), std::string::npos);
}

TEST(Descriptions, BehavioursTakeTheLabelsTheyMostlyCover) {
  const auto read = parse_descriptions("t\tjacks, jog, squats\nt\t0-4\tjacks\nt\t4-8\tjog\nt\t8-12\tsquats\n"
                                       "u\t0-2\tstand\nu\t2-6\twalk\n",
                                       "d.tsv");
  ASSERT_TRUE(read) << read.error().describe();
  const std::vector<std::pair<double, double>> spans{{0, 4.2}, {3.5, 9.6}, {9.0, 12}, {20, 25}};
  const ClipDescription t = describe_clip(*read, "/data/t.bvh", spans);
  ASSERT_TRUE(t.found);
  EXPECT_EQ(t.clip, "jacks, jog, squats");
  ASSERT_EQ(t.behaviors.size(), 4U);
  EXPECT_EQ(t.behaviors[0], "jacks");        // 0.2 s of jog is not a quarter of it
  EXPECT_EQ(t.behaviors[1], "jog, squats");  // 4 s of jog, 1.6 s of squats: both count
  EXPECT_EQ(t.behaviors[2], "squats");
  EXPECT_EQ(t.behaviors[3], "jacks, jog, squats");  // outside every label: the trial's
  // No trial line: the clip lists its labels in order.
  const ClipDescription u = describe_clip(*read, "/data/u.glb#1", spans);
  ASSERT_TRUE(u.found);
  EXPECT_EQ(u.clip, "stand, walk");
  EXPECT_EQ(u.behaviors[0], "stand, walk");
  EXPECT_FALSE(describe_clip(*read, "/data/v.bvh", spans).found);
}

TEST(Descriptions, AnAnimationsOwnLineComesBeforeItsFiles) {
  const auto read = parse_descriptions("take\tboth\ntake#1\tthe second\n", "d.tsv");
  ASSERT_TRUE(read) << read.error().describe();
  EXPECT_EQ(describe_clip(*read, "/x/take.glb#1", {}).clip, "the second");
  EXPECT_EQ(describe_clip(*read, "/x/take.glb#0", {}).clip, "both");
}

TEST(Descriptions, TakeNamesDescribeUnlessAnExporterMadeThemUp) {
  EXPECT_EQ(take_description("Walk_Forward"), "Walk_Forward");
  EXPECT_EQ(take_description("Armature|jump over"), "jump over");
  EXPECT_EQ(take_description("Take 001"), "");
  EXPECT_EQ(take_description("mixamo.com"), "");
  EXPECT_EQ(take_description("ArmatureAction|Action.001"), "");
  EXPECT_EQ(take_description(""), "");
}

}  // namespace
}  // namespace ps
