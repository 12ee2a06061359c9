// BVH reader on malformed and unusual input: every file here has broken some
// well-known loader. Bad files must give a bad_input error at the right line; odd
// but valid files (CR-only, tabs, UTF-8 names, ...) must parse.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "io/bvh.hpp"

namespace ps {
namespace {

// A small valid file; tests below break it one line at a time (1-based numbers).
const std::vector<std::string> kGood = {
    "HIERARCHY",                                                                 // 1
    "ROOT hip",                                                                  // 2
    "{",                                                                         // 3
    "  OFFSET 0 100 0",                                                          // 4
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",  // 5
    "  JOINT chest",                                                             // 6
    "  {",                                                                       // 7
    "    OFFSET 0 10 0",                                                         // 8
    "    CHANNELS 3 Zrotation Xrotation Yrotation",                              // 9
    "    End Site",                                                              // 10
    "    {",                                                                     // 11
    "      OFFSET 0 5 0",                                                        // 12
    "    }",                                                                     // 13
    "  }",                                                                       // 14
    "}",                                                                         // 15
    "MOTION",                                                                    // 16
    "Frames: 2",                                                                 // 17
    "Frame Time: 0.0333333",                                                     // 18
    "1 2 3 0 0 0 0 0 0",                                                         // 19
    "4 5 6 10 20 30 40 50 60",                                                   // 20
};

std::string join(const std::vector<std::string>& lines, const std::string& eol = "\n") {
  std::string out;
  for (const auto& line : lines) out += line + eol;
  return out;
}
std::string replaced(int line, const std::string& text) {
  auto lines = kGood;
  lines[static_cast<std::size_t>(line - 1)] = text;
  return join(lines);
}
std::string without(int line) {
  auto lines = kGood;
  lines.erase(lines.begin() + (line - 1));
  return join(lines);
}
std::string first_lines(int count) {
  return join(std::vector<std::string>(kGood.begin(), kGood.begin() + count));
}
std::string inserted(int before, const std::string& text) {
  auto lines = kGood;
  lines.insert(lines.begin() + (before - 1), text);
  return join(lines);
}

struct BadCase {
  std::string name;
  std::string text;
  int line;
  std::string message;  // a part of the message
  int column = -1;      // -1: not checked
};

std::vector<BadCase> bad_cases() {
  std::string deep = "HIERARCHY\nROOT j0\n{\nOFFSET 0 1 0\n";
  for (int i = 1; i < 100000; ++i) deep += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
  const std::string channels_after_child = [] {
    auto lines = kGood;
    const std::string channels = lines[4];
    lines.erase(lines.begin() + 4);
    lines.insert(lines.begin() + 13, channels);  // after chest's '}' (now line 14)
    return join(lines);
  }();
  return {
      {"empty", "", 1, "empty"},
      {"binary", std::string("HIER\0\x01\xff\xfe", 8), 1, "binary", 5},
      {"binary_line3", "HIERARCHY\nROOT a\n\x01\x02garbage", 3, "binary", 1},
      {"no_hierarchy", join({"ROOT hip", "{"}), 1, "expected HIERARCHY"},
      {"truncated_hierarchy", first_lines(9), 9, "truncated"},
      {"truncated_offset", first_lines(7) + "    OFFSET 0 10", 8, "OFFSET needs 3 numbers"},
      {"truncated_before_motion", first_lines(15), 15, "no MOTION"},
      {"truncated_motion_line", first_lines(19) + "4 5 6 10 20", 20, "5 numbers"},
      {"too_few_motion_lines", first_lines(19), 17, "'Frames: 2' but the file has only 1", 9},
      {"too_many_motion_lines", join(kGood) + "0 0 0 0 0 0 0 0 0\n", 21, "more motion lines"},
      {"frames_zero", replaced(17, "Frames: 0"), 17, "no frames"},
      {"frames_negative", replaced(17, "Frames: -1"), 17, "negative"},
      {"frames_nan", replaced(17, "Frames: NaN"), 17, "expected an integer"},
      {"frames_1e12", replaced(17, "Frames: 1000000000000"), 17, "Frames"},
      {"frames_huge_int", replaced(17, "Frames: 2000000000"), 17, "only 2 motion lines"},
      {"frame_time_zero", replaced(18, "Frame Time: 0"), 18, "frame time"},
      {"frame_time_negative", replaced(18, "Frame Time: -0.01"), 18, "frame time"},
      {"frame_time_nan", replaced(18, "Frame Time: nan"), 18, "non-finite"},
      // A frame time outside 1e-4 to 10 s once made resampling abort (1e308: an
      // infinite frame count) or allocate gigabytes (100 s).
      {"frame_time_1e308", replaced(18, "Frame Time: 1e308"), 18, "outside 0.0001 to 10 s", 13},
      {"frame_time_100", replaced(18, "Frame Time: 100"), 18, "outside 0.0001 to 10 s", 13},
      {"frame_time_1e-308", replaced(18, "Frame Time: 1e-308"), 18, "outside", 13},
      {"frame_time_1e-5", replaced(18, "Frame Time: 0.00001"), 18, "outside", 13},
      {"channels_after_child", channels_after_child, 14, "CHANNELS after a child"},
      {"position_after_rotation",
       replaced(5, "CHANNELS 6 Zrotation Xrotation Yrotation Xposition Yposition Zposition"), 5,
       "position channel 'Xposition' after a rotation"},
      {"channel_count_too_big",
       replaced(5, "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation"), 5,
       "followed by 5 channel names"},
      {"channel_count_too_small", replaced(9, "CHANNELS 2 Zrotation Xrotation Yrotation"), 9,
       "followed by 3 channel names"},
      {"channel_count_seven", replaced(9, "CHANNELS 7 Zrotation Xrotation Yrotation"), 9,
       "between 0 and 6"},
      {"unknown_channel", replaced(9, "CHANNELS 3 Zrotation Wrotation Yrotation"), 9,
       "unknown channel", 22},
      {"duplicate_channel", replaced(9, "CHANNELS 3 Zrotation Zrotation Yrotation"), 9,
       "duplicate channel"},
      {"motion_line_short", replaced(19, "1 2 3 0 0 0 0 0"), 19, "8 numbers"},
      {"motion_line_long", replaced(19, "1 2 3 0 0 0 0 0 0 0"), 19, "10 numbers"},
      {"glued_numbers", replaced(19, "1 2 3 0.0-7.5 0 0 0 0"), 19, "expected a number", 7},
      {"motion_nan", replaced(19, "1 2 3 nan 0 0 0 0 0"), 19, "non-finite", 7},
      {"motion_inf", replaced(19, "1 2 3 0 inf 0 0 0 0"), 19, "non-finite", 9},
      {"motion_overflow", replaced(19, "1 2 3 0 0 1e999 0 0 0"), 19, "out of range", 11},
      {"offset_nan", replaced(8, "    OFFSET 0 nan 0"), 8, "non-finite"},
      {"offset_overflow", replaced(8, "    OFFSET 0 1e999 0"), 8, "out of range"},
      {"duplicate_name", replaced(6, "  JOINT hip"), 6, "first at line 2"},
      // Latin-1 names once aborted JSON output (info --json, import).
      {"name_latin1", replaced(6, "  JOINT \xD6il_gauche"), 6, "joint name '\\xD6il_gauche' is not UTF-8", 9},
      {"name_cut_utf8", replaced(6, "  JOINT arm\xC3"), 6, "is not UTF-8 (byte 0xC3)", 12},
      {"unknown_keyword", replaced(8, "    OFSET 0 10 0"), 8, "unknown keyword 'OFSET'"},
      {"missing_open_brace", without(7), 7, "missing '{' after 'chest'"},
      {"missing_close_brace", without(14), 15, "missing '}' for joint 'hip'"},
      {"unmatched_close_brace", inserted(15, "}"), 16, "expected MOTION"},
      {"second_root", inserted(16, "ROOT other\n{\nOFFSET 0 0 0\n}"), 16,
       "second ROOT (the first is at line 2)"},
      {"second_root_inside", replaced(6, "  ROOT chest"), 6, "second ROOT"},
      {"joint_without_name", replaced(6, "  JOINT"), 6, "without a name"},
      {"end_site_channels", inserted(12, "CHANNELS 3 Zrotation Xrotation Yrotation"), 12,
       "End Site cannot have CHANNELS"},
      {"missing_offset", without(8), 13, "has no OFFSET"},
      {"second_offset", inserted(9, "OFFSET 0 1 0"), 9, "second OFFSET"},
      {"end_without_site", replaced(10, "    End"), 10, "End Site"},
      {"no_frames_line", replaced(17, "Frame: 2"), 17, "expected 'Frames:'"},
      {"no_frame_time", replaced(18, "FrameTime: 0.1"), 18, "expected 'Frame Time:'"},
      {"motion_before_root", "HIERARCHY\nMOTION\nFrames: 1\n", 2, "before any ROOT"},
      {"nested_100000_deep", deep, 2 + 3 * 513, "deeper than 512"},
  };
}

TEST(BvhBadInput, EveryCaseIsABadInputErrorAtTheRightLine) {
  for (const BadCase& c : bad_cases()) {
    SCOPED_TRACE(c.name);
    const auto clip = parse_bvh(c.text, "bad.bvh");
    ASSERT_FALSE(clip.has_value());
    const Error& error = clip.error();
    EXPECT_EQ(error.kind, ErrorKind::bad_input);
    EXPECT_EQ(error.file, "bad.bvh");
    EXPECT_EQ(error.line, c.line) << error.describe();
    EXPECT_NE(error.message.find(c.message), std::string::npos) << error.describe();
    if (c.column >= 0) {
      EXPECT_EQ(error.column, c.column) << error.describe();
    }
    EXPECT_NE(error.describe().find("bad.bvh:" + std::to_string(c.line)), std::string::npos);
  }
}

TEST(BvhBadInput, BadUnitOptionIsAUsageError) {
  ReadOptions options;
  options.bvh_unit_m = -1.0;
  const auto clip = parse_bvh(join(kGood), "good.bvh", options);
  ASSERT_FALSE(clip.has_value());
  EXPECT_EQ(clip.error().kind, ErrorKind::usage);
}

TEST(BvhBadInput, MissingFileIsAnIoError) {
  const auto clip = read_bvh("/nonexistent/dir/none.bvh");
  ASSERT_FALSE(clip.has_value());
  EXPECT_EQ(clip.error().kind, ErrorKind::io);
}

// Every prefix of a valid file, and the file with any one byte replaced, either
// parses or gives a bad_input error with a line number (no crash, no hang).
TEST(BvhBadInput, PrefixesAndMutationsNeverCrash) {
  const std::string good = join(kGood);
  int parsed = 0;
  for (std::size_t n = 0; n <= good.size(); ++n) {
    const auto clip = parse_bvh(good.substr(0, n), "prefix.bvh");
    if (clip) {
      ++parsed;
      continue;
    }
    EXPECT_EQ(clip.error().kind, ErrorKind::bad_input) << n;
    EXPECT_GE(clip.error().line, 1) << n << ": " << clip.error().describe();
  }
  // Only cuts inside the last motion line's final number (or its newline) parse.
  EXPECT_GE(parsed, 2);
  EXPECT_LE(parsed, 3);
  for (std::size_t i = 0; i < good.size(); ++i) {
    for (const char c : {'\0', '{', '}', ' ', '\n', '9', '-', 'x', '\xff'}) {
      std::string mutated = good;
      mutated[i] = c;
      const auto clip = parse_bvh(mutated, "mutated.bvh");
      if (!clip) {
        EXPECT_EQ(clip.error().kind, ErrorKind::bad_input);
        EXPECT_GE(clip.error().line, 1) << clip.error().describe();
      }
    }
  }
}

// --- Odd but valid files -----------------------------------------------------

Clip parse_ok(const std::string& text) {
  auto clip = parse_bvh(text, "odd.bvh");
  EXPECT_TRUE(clip.has_value()) << (clip ? "" : clip.error().describe());
  if (!clip) return Clip{};
  return std::move(*clip);
}

TEST(BvhOddInput, LineEndsAndBlanksDoNotMatter) {
  const Clip lf = parse_ok(join(kGood));
  ASSERT_EQ(lf.frames, 2);
  std::string tabs = join(kGood);
  for (char& c : tabs) {
    if (c == ' ') c = '\t';
  }
  std::string no_final_newline = join(kGood);
  no_final_newline.pop_back();
  for (const std::string& text : {join(kGood, "\r"), join(kGood, "\r\n"), tabs, no_final_newline,
                                  "\xEF\xBB\xBF" + join(kGood), join(kGood) + "\n\n  \n"}) {
    const Clip clip = parse_ok(text);
    ASSERT_EQ(clip.frames, 2);
    ASSERT_EQ(clip.joint_count(), lf.joint_count());
    EXPECT_EQ(clip.rotations.back().coeffs(), lf.rotations.back().coeffs());
    EXPECT_EQ(clip.translations.back(), lf.translations.back());
  }
  // Errors in a CR-only file still name the right line.
  auto lines = kGood;
  lines[18] = "1 2 3 x 0 0 0 0 0";
  const auto bad = parse_bvh(join(lines, "\r"), "cr.bvh");
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().line, 19);
}

TEST(BvhOddInput, NamesWithSpacesColonsDotsAndUtf8) {
  for (const std::string name : {"Left Arm", "mixamorig:LeftArm", "arm.L", "\xC3\xA9paule"}) {
    const Clip clip = parse_ok(replaced(6, "  JOINT " + name + "  "));
    ASSERT_EQ(clip.joint_count(), 3);
    EXPECT_EQ(clip.skeleton->joint_name(1), name);
    EXPECT_EQ(clip.skeleton->joint_name(2), name + "_end");
  }
  // A '{' at the end of the name line opens the block.
  const Clip same_line =
      parse_ok(without(7).replace(join(kGood).find("  JOINT chest"), 13, "  JOINT chest {"));
  EXPECT_EQ(same_line.skeleton->joint_name(1), "chest");
}

// The edges of the frame time limits parse (the writer's 10000 fps prints 0.0001).
TEST(BvhOddInput, FrameTimesAtTheLimitsParse) {
  EXPECT_DOUBLE_EQ(parse_ok(replaced(18, "Frame Time: 10")).fps, 0.1);
  EXPECT_DOUBLE_EQ(parse_ok(replaced(18, "Frame Time: 0.0001")).fps, 10000.0);
  EXPECT_TRUE(frame_rate_in_range(1.0 / 0.0333333));
  EXPECT_FALSE(frame_rate_in_range(0.05));
  EXPECT_FALSE(frame_rate_in_range(std::nan("")));
}

TEST(BvhOddInput, MixedChannelCountsPartialRotationsAndMissingEndSite) {
  // Root with 3 channels, a joint with 2 rotation channels, one with none, a
  // zero-length bone, and a leaf JOINT without End Site.
  const std::string text = join({"HIERARCHY",
                                 "ROOT hip",
                                 "{",
                                 "OFFSET 1 2 3",
                                 "CHANNELS 3 Yrotation Xrotation Zrotation",
                                 "JOINT a",
                                 "{",
                                 "OFFSET 0 0 0",
                                 "CHANNELS 2 Zrotation Xrotation",
                                 "JOINT b",
                                 "{",
                                 "OFFSET 0 150 0",
                                 "CHANNELS 0",
                                 "}",
                                 "}",
                                 "}",
                                 "MOTION",
                                 "Frames: 1",
                                 "Frame Time: 0.01",
                                 "0 0 0 90 90"});
  const Clip clip = parse_ok(text);
  ASSERT_EQ(clip.joint_count(), 3);
  EXPECT_FALSE(clip.skeleton->is_end_site(2));
  ASSERT_EQ(clip.translated_joints, std::vector<int>{0});
  EXPECT_TRUE(clip.translations[0].isApprox(Vec3(0.01, 0.02, 0.03)));
  EXPECT_TRUE(clip.skeleton->offset_m(1).isZero(0.0));
  const Quat expected = axis_rotation(Axis::z, kPi / 2) * axis_rotation(Axis::x, kPi / 2);
  EXPECT_TRUE(clip.rotations[1].isApprox(expected, 1e-12));
  EXPECT_TRUE(clip.rotations[2].isApprox(Quat::Identity()));
}

}  // namespace
}  // namespace ps
