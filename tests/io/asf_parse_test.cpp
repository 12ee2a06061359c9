// parse_asf: malformed skeleton files first (each must name the file and line),
// then the conventions it fixes (units, normalised directions, line endings).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "io/asf_amc.hpp"

namespace ps {
namespace {

// Line numbers in the comments are the ones the tests below rely on.
const std::string kAsf =
    ":version 1.10\n"                      // 1
    ":name test\n"                         // 2
    ":units\n"                             // 3
    "  mass 1.0\n"                         // 4
    "  length 0.45\n"                      // 5
    "  angle deg\n"                        // 6
    ":root\n"                              // 7
    "   order TX TY TZ RX RY RZ\n"         // 8
    "   axis XYZ\n"                        // 9
    "   position 0 0 0\n"                  // 10
    "   orientation 0 0 0\n"               // 11
    ":bonedata\n"                          // 12
    "  begin\n"                            // 13
    "     id 1\n"                          // 14
    "     name a\n"                        // 15
    "     direction 0 2 0\n"               // 16
    "     length 2\n"                      // 17
    "     axis 0 0 0 XYZ\n"                // 18
    "     dof rx ry rz\n"                  // 19
    "     limits (-10 10)\n"               // 20
    "            (-20.0 20.0)\n"           // 21
    "            (-inf inf)\n"             // 22
    "  end\n"                              // 23
    "  begin\n"                            // 24
    "     id 2\n"                          // 25
    "     name b\n"                        // 26
    "     direction 1 0 0\n"               // 27
    "     length 1\n"                      // 28
    "     axis 0 0 90 XYZ\n"               // 29
    "     dof rx\n"                        // 30
    "     limits (-10 10)\n"               // 31
    "  end\n"                              // 32
    ":hierarchy\n"                         // 33
    "  begin\n"                            // 34
    "    root a\n"                         // 35
    "    a b\n"                            // 36
    "  end\n";                             // 37

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The first `lines` lines of the text.
std::string head(const std::string& text, int lines) {
  std::size_t at = 0;
  for (int i = 0; i < lines; ++i) at = text.find('\n', at) + 1;
  return text.substr(0, at);
}

void expect_bad(const std::string& text, int line, const std::string& words,
                ErrorKind kind = ErrorKind::bad_input) {
  const auto result = parse_asf(text, "t.asf");
  ASSERT_FALSE(result) << "expected an error mentioning '" << words << "'";
  EXPECT_EQ(result.error().kind, kind) << result.error().describe();
  EXPECT_EQ(result.error().file, "t.asf");
  EXPECT_EQ(result.error().line, line) << result.error().describe();
  EXPECT_NE(result.error().message.find(words), std::string::npos) << result.error().describe();
}

TEST(AsfParse, RejectsEmptyAndBinaryFiles) {
  expect_bad("", 1, "empty");
  expect_bad("\n  \n# only a comment\n", 3, "no content");
  expect_bad(std::string(":version 1.10\n\x01\x02\x7f") + '\0' + "garbage", 2, "binary");
}

TEST(AsfParse, RejectsTruncatedFiles) {
  expect_bad(head(kAsf, 19), 19, "no 'end'");  // mid bone block
  expect_bad(head(kAsf, 35), 35, "no 'end'");  // mid hierarchy
  expect_bad(head(kAsf, 33), 33, ":hierarchy is empty");
  expect_bad(head(kAsf, 32), 32, "no :hierarchy");
  // A bone block interrupted by the next section.
  expect_bad(replaced(kAsf, "  end\n  begin\n", "  end\n  begin\n:hierarchy\n"), 25, "no 'end'");
}

TEST(AsfParse, RejectsMissingSections) {
  expect_bad(replaced(kAsf, ":root\n   order TX TY TZ RX RY RZ\n   axis XYZ\n   position 0 0 0\n"
                            "   orientation 0 0 0\n", ""), 32, "no :root");
  const std::string no_bones = kAsf.substr(0, kAsf.find(":bonedata")) + kAsf.substr(kAsf.find(":hierarchy"));
  expect_bad(no_bones, 12, ":bonedata");
  expect_bad(replaced(kAsf, ":version", ":versio"), 1, "unknown section");
  expect_bad(replaced(kAsf, ":version 1.10\n", "version 1.10\n"), 1, "section keyword");
}

TEST(AsfParse, RejectsIncompleteBones) {
  expect_bad(replaced(kAsf, "     name a\n", ""), 13, "no 'name'");
  expect_bad(replaced(kAsf, "     direction 0 2 0\n", ""), 13, "no 'direction'");
  expect_bad(replaced(kAsf, "     length 2\n", ""), 13, "no 'length'");
  expect_bad(replaced(kAsf, "     length 2\n", "     length\n"), 17, "needs more numbers");
  expect_bad(replaced(kAsf, "direction 0 2 0", "direction 0 2"), 16, "needs more numbers");
  expect_bad(replaced(kAsf, "direction 0 2 0", "direction 0 2 0 4"), 16, "unexpected '4'");
  expect_bad(replaced(kAsf, "     length 2\n", "     length 2\n     length 3\n"), 18, "twice");
  expect_bad(replaced(kAsf, "     length 2\n", "     colour red\n"), 17, "unknown bone field");
  expect_bad(replaced(kAsf, "     length 2\n", "     length -2\n"), 17, "negative");
  expect_bad(replaced(kAsf, "name a", "name root"), 15, "'root'");
}

TEST(AsfParse, RejectsBadDofsAndLimits) {
  expect_bad(replaced(kAsf, "dof rx ry rz", "dof rx rq rz"), 19, "unknown dof 'rq'");
  expect_bad(replaced(kAsf, "dof rx ry rz", "dof rx ry rx"), 19, "twice");
  expect_bad(replaced(kAsf, "dof rx ry rz", "dof rx ry l"), 19, "not supported", ErrorKind::unsupported);
  expect_bad(replaced(kAsf, "            (-inf inf)\n", ""), 20, "2 limits for 3 dofs");
  expect_bad(replaced(kAsf, "            (-inf inf)\n", "            (-inf inf) (1 2)\n"), 20,
             "4 limits for 3 dofs");
  expect_bad(replaced(kAsf, "(-20.0 20.0)", "(-20.0 20.0"), 21, "')'");
  expect_bad(replaced(kAsf, "(-20.0 20.0)", "(-20.0)"), 21, "two numbers");
  expect_bad(replaced(kAsf, "(-20.0 20.0)", "(-20.0 nan)"), 21, "non-finite");
  expect_bad(replaced(kAsf, "axis 0 0 90 XYZ", "axis 0 0 90 XYX"), 29, "permutation");
  expect_bad(replaced(kAsf, "order TX TY TZ RX RY RZ", "order TX TY TZ RX RY RW"), 8, "root channel");
}

// Numbers a double holds as written but not once scaled to metres or degrees (radians
// times 57.3, lengths divided by a small :units length) are named at their line.
TEST(AsfParse, RejectsValuesThatOverflowOnceScaled) {
  const std::string radians = replaced(kAsf, "  angle deg\n", "  angle rad\n");
  expect_bad(replaced(radians, "axis 0 0 90 XYZ", "axis 0 0 1.1e307 XYZ"), 24, "'b''s axis angles are too large");
  expect_bad(replaced(radians, "   orientation 0 0 0\n", "   orientation 0 1e307 0\n"), 11,
             "orientation angles are too large");
  const std::string tiny_unit = replaced(kAsf, "  length 0.45\n", "  length 1e-300\n");
  expect_bad(replaced(tiny_unit, "   position 0 0 0\n", "   position 0 1e300 0\n"), 10, "position is too far out");
  // Large but finite once scaled: accepted.
  EXPECT_TRUE(parse_asf(replaced(radians, "axis 0 0 90 XYZ", "axis 0 0 1e300 XYZ"), "t.asf"));
}

TEST(AsfParse, RejectsBadNumbers) {
  for (const std::string bad : {"nan", "inf", "-inf", "1e999", "0.0-7.5", "1..2", "0x10", "--1", ""}) {
    const std::string direction = "direction " + bad + " 2 0";
    expect_bad(replaced(kAsf, "direction 0 2 0", direction), 16, bad.empty() ? "needs more" : "");
  }
  expect_bad(replaced(kAsf, "length 0.45", "length 0"), 5, "positive");
  expect_bad(replaced(kAsf, "angle deg", "angle grad"), 6, "deg or rad");
  expect_bad(replaced(kAsf, "id 2", "id 99999999999"), 25, "out of range");
}

TEST(AsfParse, RejectsBadHierarchies) {
  const auto with_hierarchy = [](const std::string& lines) {
    return replaced(kAsf, "    root a\n    a b\n", lines);
  };
  expect_bad(with_hierarchy("    root\n    a b\n    b a\n"), 37, "cycle");
  expect_bad(with_hierarchy("    root a\n    a c\n"), 36, "unknown bone 'c'");
  expect_bad(with_hierarchy("    root a\n    c b\n"), 36, "unknown bone 'c'");
  expect_bad(with_hierarchy("    root a b\n    a b\n"), 36, "already has a parent (line 35)");
  expect_bad(with_hierarchy("    root a\n    a a\n"), 36, "already has a parent");
  expect_bad(with_hierarchy("    root a\n    a root\n"), 36, "root cannot be a child");
  expect_bad(with_hierarchy("    root a\n"), 24, "'b' is not in :hierarchy");
  expect_bad(kAsf + "junk\n", 38, "after the end of :hierarchy");
  expect_bad(kAsf + ":hierarchy\n begin\n end\n", 38, "second :hierarchy");
}

TEST(AsfParse, RejectsDuplicateBoneNames) {
  expect_bad(replaced(kAsf, "name b", "name a"), 24, "duplicate bone name 'a' (first at line 13)");
}

TEST(AsfParse, ZeroDirectionNeedsZeroLength) {
  expect_bad(replaced(kAsf, "direction 1 0 0", "direction 0 0 0"), 24, "zero direction");
  auto zero = parse_asf(replaced(replaced(kAsf, "direction 1 0 0", "direction 0 0 0"), "length 1\n",
                                 "length 0\n"), "t.asf");
  ASSERT_TRUE(zero) << zero.error().describe();
  EXPECT_EQ(zero->bones[1].length_m, 0.0);
}

TEST(AsfParse, ReadsFieldsAndConvertsUnits) {
  auto skeleton = parse_asf(kAsf, "t.asf");
  ASSERT_TRUE(skeleton) << skeleton.error().describe();
  EXPECT_EQ(skeleton->file, "t.asf");
  EXPECT_EQ(skeleton->name, "test");
  EXPECT_NEAR(skeleton->length_unit_m, 0.056444, 1e-6);
  ASSERT_EQ(skeleton->bones.size(), 2u);
  const AsfBone& a = skeleton->bones[0];
  EXPECT_EQ(a.name, "a");
  EXPECT_EQ(a.parent, -1);
  EXPECT_EQ(a.line, 13);
  EXPECT_NEAR(a.length_m, 2 * 0.0254 / 0.45, 1e-12);
  EXPECT_TRUE(a.direction.isApprox(Vec3(0, 1, 0)));  // normalised
  EXPECT_EQ(a.dofs, (std::vector<AsfDof>{AsfDof::rx, AsfDof::ry, AsfDof::rz}));
  ASSERT_EQ(a.limits.size(), 3u);
  EXPECT_EQ(a.limits[1], std::make_pair(-20.0, 20.0));
  EXPECT_TRUE(std::isinf(a.limits[2].first) && a.limits[2].first < 0);
  const AsfBone& b = skeleton->bones[1];
  EXPECT_EQ(b.parent, 0);
  EXPECT_EQ(b.id, 2);
  EXPECT_TRUE(b.axis_deg.isApprox(Vec3(0, 0, 90)));
  EXPECT_EQ(skeleton->root_order.size(), 6u);
  EXPECT_EQ(skeleton->find_bone("b"), 1);
  EXPECT_EQ(skeleton->find_bone("c"), -1);

  // Radians: axis angles are stored in degrees, lengths still scaled.
  auto radians = parse_asf(replaced(kAsf, "angle deg", "angle rad"), "t.asf");
  ASSERT_TRUE(radians);
  EXPECT_FALSE(radians->angles_in_degrees);
  EXPECT_NEAR(radians->bones[1].axis_deg.z(), 90.0 * 180.0 / kPi, 1e-9);

  // Units on the section line itself.
  auto one_line = parse_asf(replaced(kAsf, ":units\n  mass 1.0\n  length 0.45\n  angle deg\n",
                                     ":units mass 1.0 length 0.5 angle deg\n"), "t.asf");
  ASSERT_TRUE(one_line) << one_line.error().describe();
  EXPECT_NEAR(one_line->length_unit_m, 0.0508, 1e-12);
}

void expect_same(const AsfSkeleton& x, const AsfSkeleton& y) {
  ASSERT_EQ(x.bones.size(), y.bones.size());
  for (std::size_t i = 0; i < x.bones.size(); ++i) {
    EXPECT_EQ(x.bones[i].name, y.bones[i].name);
    EXPECT_EQ(x.bones[i].parent, y.bones[i].parent);
    EXPECT_EQ(x.bones[i].line, y.bones[i].line);
    EXPECT_EQ(x.bones[i].dofs, y.bones[i].dofs);
    EXPECT_EQ(x.bones[i].limits, y.bones[i].limits);
    EXPECT_EQ(x.bones[i].length_m, y.bones[i].length_m);
  }
}

TEST(AsfParse, AcceptsOtherLineEndingsTabsAndHighBytes) {
  auto plain = parse_asf(kAsf, "t.asf");
  ASSERT_TRUE(plain);
  std::string crlf, cr, tabs;
  for (const char c : kAsf) {
    crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
    cr += c == '\n' ? '\r' : c;
    tabs += c == ' ' ? '\t' : c;
  }
  for (const std::string* text : {&crlf, &cr, &tabs}) {
    auto other = parse_asf(*text, "t.asf");
    ASSERT_TRUE(other) << other.error().describe();
    expect_same(*plain, *other);
  }
  // No final newline.
  auto unterminated = parse_asf(kAsf.substr(0, kAsf.size() - 1), "t.asf");
  ASSERT_TRUE(unterminated) << unterminated.error().describe();
  // Non-ASCII (UTF-8) names.
  const std::string name = "b\xC3\xA9";
  auto high = parse_asf(replaced(replaced(kAsf, "name b", "name " + name), "a b\n", "a " + name + "\n"), "t.asf");
  ASSERT_TRUE(high) << high.error().describe();
  EXPECT_EQ(high->bones[1].name, name);
  EXPECT_EQ(high->bones[1].parent, 0);
}

// Bone names end up in JSON (info --json, the index): a Latin-1 name is refused where
// it stands instead of aborting a JSON dump later.
TEST(AsfParse, RejectsBoneNamesThatAreNotUtf8) {
  const std::string text = replaced(replaced(kAsf, "name b", "name b\xC3\xA9\xFF"), "a b\n", "a b\xC3\xA9\xFF\n");
  expect_bad(text, 26, "bone name 'b\xC3\xA9\\xFF' is not UTF-8");
  EXPECT_EQ(parse_asf(text, "t.asf").error().column, 14);
  // The skeleton's :name is only shown: malformed bytes become U+FFFD.
  auto named = parse_asf(replaced(kAsf, ":name test", ":name t\xE9st"), "t.asf");
  ASSERT_TRUE(named) << named.error().describe();
  EXPECT_EQ(named->name, "t\xEF\xBF\xBDst");
}

TEST(AsfParse, DeepChainParsesWithoutRecursion) {
  constexpr int kBones = 100000;
  std::string text = head(kAsf, 12);
  std::string hierarchy = ":hierarchy\nbegin\nroot b0\n";
  for (int i = 0; i < kBones; ++i) {
    text += "begin\nname b" + std::to_string(i) + "\ndirection 0 1 0\nlength 1\ndof rx\nend\n";
    if (i > 0) hierarchy += "b" + std::to_string(i - 1) + " b" + std::to_string(i) + "\n";
  }
  text += hierarchy + "end\n";
  auto skeleton = parse_asf(text, "deep.asf");
  ASSERT_TRUE(skeleton) << skeleton.error().describe();
  ASSERT_EQ(skeleton->bones.size(), static_cast<std::size_t>(kBones));
  EXPECT_EQ(skeleton->bones.back().parent, kBones - 2);
  // Too deep for a Skeleton: a clean error naming the file, not a crash.
  AmcMotion motion;
  motion.values_per_frame = 6 + kBones;
  auto clip = build_clip(*skeleton, motion);
  ASSERT_FALSE(clip);
  EXPECT_EQ(clip.error().kind, ErrorKind::bad_input);
  EXPECT_EQ(clip.error().file, "deep.asf");
  EXPECT_NE(clip.error().message.find("deeper"), std::string::npos) << clip.error().describe();
}

}  // namespace
}  // namespace ps
