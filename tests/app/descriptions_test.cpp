// Description files (import --descriptions): trial<TAB>description lines, UTF-8 only.
#include <gtest/gtest.h>

#include "app/import.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

TEST(Descriptions, ReadsTrialsSkippingHeaderCommentsAndThirdColumn) {
  const auto read = parse_descriptions("\xEF\xBB\xBFtrial\tdescription\n# note\n\n09_03\trun\tsubject 9\r\n"
                                       "14_06\tjumping jacks, \xC3\xA9tirements\n",
                                       "d.tsv");
  ASSERT_TRUE(read) << read.error().describe();
  EXPECT_EQ(read->size(), 2U);
  EXPECT_EQ(read->at("09_03"), "run");
  EXPECT_EQ(read->at("14_06"), "jumping jacks, \xC3\xA9tirements");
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
  EXPECT_EQ(read->at("02_01"), "walk");
}

}  // namespace
}  // namespace ps
