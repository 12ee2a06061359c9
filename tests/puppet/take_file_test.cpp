// Take files: every malformed input the spec names is an error with file, line,
// column and the problem; then what is accepted; then write -> read round trips.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "core/file.hpp"
#include "puppet/take_file.hpp"

namespace ps {
namespace {

const std::string kHeader =
    "time_s,torso_qw,torso_qx,torso_qy,torso_qz,l_shoulder_abd,l_shoulder_flex,l_shoulder_twist,"
    "l_elbow_flex,r_shoulder_abd,r_shoulder_flex,r_shoulder_twist,r_elbow_flex,l_hip_flex,"
    "l_hip_abd,l_knee_flex,r_hip_flex,r_hip_abd,r_knee_flex";

std::string sample(double t, const std::string& quat = "1,0,0,0") {
  return fmt::format("{},{},10,20,30,40,-10,-20,-30,-40,5,6,7,8,9,10\n", t, quat);
}

std::string good_body() { return sample(0.0) + sample(1.0 / 60) + sample(2.0 / 60); }

Error parse_error(const std::string& text) {
  auto take = parse_take(text, "x.take.csv");
  EXPECT_FALSE(take) << "accepted:\n" << text;
  return take ? Error{} : take.error();
}

void expect_error(const std::string& text, int line, int column, const std::string& words) {
  const Error e = parse_error(text);
  EXPECT_EQ(e.kind, ErrorKind::bad_input);
  EXPECT_EQ(e.file, "x.take.csv");
  EXPECT_EQ(e.line, line) << e.describe();
  EXPECT_EQ(e.column, column) << e.describe();
  EXPECT_NE(e.message.find(words), std::string::npos) << e.describe();
}

std::string header_with(const std::string& from, const std::string& to) {
  std::string h = kHeader;
  h.replace(h.find(from), from.size(), to);
  return h;
}

TEST(TakeFileErrors, EmptyFileAndBinaryGarbage) {
  expect_error("", 0, 0, "empty file");
  expect_error("\xEF\xBB\xBF", 0, 0, "empty file");
  expect_error(std::string("\x7F" "ELF\x02\x01\x01\0\0\0", 10), 0, 0, "binary");
  expect_error(kHeader + "\n" + std::string("0,1,0\0,0", 8) + "\n", 0, 0, "binary");
}

TEST(TakeFileErrors, MissingHeader) {
  expect_error("# only a comment\n\n", 2, 0, "no header");
  expect_error("# comment\n" + good_body(), 2, 0, "no header");
}

TEST(TakeFileErrors, MisspelledColumnIsNamedWithItsColumn) {
  const std::string h = header_with("l_elbow_flex", "l_elbw_flex");
  const Error e = parse_error(h + "\n" + good_body());
  EXPECT_EQ(e.line, 1);
  EXPECT_EQ(e.column, static_cast<int>(h.find("l_elbw_flex")) + 1);
  EXPECT_NE(e.message.find("'l_elbw_flex'"), std::string::npos) << e.message;
  EXPECT_NE(e.message.find("'l_elbow_flex'"), std::string::npos) << e.message;
  EXPECT_NE(e.message.find("misspelled"), std::string::npos) << e.message;
}

TEST(TakeFileErrors, MissingColumnIsNamed) {
  // Dropped in the middle.
  expect_error(header_with("l_hip_abd,", "") + "\n" + good_body(), 1,
               static_cast<int>(kHeader.find("l_hip_abd")) + 1, "missing column 'l_hip_abd'");
  // Dropped at the end.
  expect_error(header_with(",r_knee_flex", "") + "\n" + good_body(), 1, 0,
               "missing column 'r_knee_flex'");
  expect_error(header_with(",r_hip_abd,r_knee_flex", "") + "\n" + good_body(), 1, 0,
               "missing columns 'r_hip_abd', 'r_knee_flex'");
}

TEST(TakeFileErrors, ExtraDuplicateAndReorderedColumns) {
  expect_error(kHeader + ",battery\n" + good_body(), 1, static_cast<int>(kHeader.size()) + 2,
               "extra column 'battery'");
  expect_error(header_with("l_hip_flex,", "l_hip_flex,pressure,") + "\n" + good_body(), 1,
               static_cast<int>(kHeader.find("l_hip_abd")) + 1, "extra) column 'pressure'");
  expect_error(header_with("torso_qx", "torso_qw") + "\n" + good_body(), 1,
               static_cast<int>(kHeader.find("torso_qx")) + 1, "duplicate column 'torso_qw'");
  expect_error(header_with("l_hip_flex,l_hip_abd", "l_hip_abd,l_hip_flex") + "\n" + good_body(), 1,
               static_cast<int>(kHeader.find("l_hip_flex")) + 1, "out of order");
}

TEST(TakeFileErrors, NonNumericNanAndInfinity) {
  const std::string text = kHeader + "\n" + sample(0) + "0.1,1,0,0,0,10,abc,30,40,-10,-20,-30,-40,5,6,7,8,9,10\n";
  const std::string line3 = "0.1,1,0,0,0,10,abc";
  expect_error(text, 3, static_cast<int>(line3.find("abc")) + 1, "l_shoulder_flex");
  expect_error(kHeader + "\n" + sample(0) + sample(0.1).replace(0, 3, "nan"), 3, 1, "time_s");
  expect_error(kHeader + "\n" + sample(0) + "0.1,1,0,0,0,10,20,inf,40,-10,-20,-30,-40,5,6,7,8,9,10\n", 3, 19,
               "l_shoulder_twist");
  expect_error(kHeader + "\n" + sample(0) + "0.1,1,0,0,0,10,20,1e999,40,-10,-20,-30,-40,5,6,7,8,9,10\n", 3,
               19, "out of range");
  expect_error(kHeader + "\n" + sample(0) + "0.1,1,0,0,0,10,20,,40,-10,-20,-30,-40,5,6,7,8,9,10\n", 3, 19,
               "empty field");
  expect_error(kHeader + "\n" + sample(0) + "0.1,1,0,0,0,10,20,3 0,40,-10,-20,-30,-40,5,6,7,8,9,10\n", 3,
               19, "expected a number");
}

TEST(TakeFileErrors, ZeroQuaternion) {
  expect_error(kHeader + "\n" + sample(0) + sample(0.1, "0,0,0,0"), 3, 5, "zero torso quaternion");
  expect_error(kHeader + "\n" + sample(0, "0,-0,0,0") + sample(0.1), 2, 3, "zero torso quaternion");
}

TEST(TakeFileErrors, TimesMustStrictlyIncrease) {
  expect_error(kHeader + "\n" + sample(0) + sample(0.5) + sample(0.5), 4, 1, "does not increase");
  expect_error(kHeader + "\n" + sample(0) + sample(0.5) + sample(0.25), 4, 1, "does not increase");
}

// Finite, increasing times could still span 1e300 s, which retargeting and the
// emulator's playback are sized by: a take lasts at most kMaxTakeSeconds.
TEST(TakeFileErrors, AbsurdDurationsAreRefusedAtTheSample) {
  expect_error(kHeader + "\n" + sample(0) + sample(1) + sample(1e300), 4, 1, "more than 3600 s after the first");
  expect_error(kHeader + "\n" + sample(-2000) + sample(1600.5), 3, 1, "more than 3600 s");
  EXPECT_TRUE(parse_take(kHeader + "\n" + sample(-1800) + sample(1800), "x.take.csv"));  // exactly an hour
  Take take;
  take.times_s = {0.0, 1e9};
  take.poses.resize(2);
  EXPECT_FALSE(validate_take(take));
}

TEST(TakeFileErrors, FewerThanTwoSamples) {
  expect_error(kHeader + "\n", 1, 0, "at least 2 samples, found 0");
  expect_error(kHeader + "\n" + sample(0) + "# the end\n", 2, 0, "at least 2 samples, found 1");
}

TEST(TakeFileErrors, WrongNumberOfFields) {
  expect_error(kHeader + "\n" + sample(0) + "0.1,1,0,0,0,10,20\n", 3, 0, "7 fields");
  expect_error(kHeader + "\n" + sample(0) + "0.1,1,0,0,0,10,20,30,40,-10,-20,-30,-40,5,6,7,8,9,10,11\n", 3,
               0, "20 fields");
}

TEST(TakeFileErrors, ValidateTakeRejectsBadTakesBuiltInCode) {
  Take take;
  take.times_s = {0.0, 0.1};
  take.poses.resize(2);
  EXPECT_TRUE(validate_take(take));
  take.times_s[1] = 0.0;
  EXPECT_FALSE(validate_take(take));
  take.times_s[1] = 0.1;
  take.poses[1].torso.coeffs() *= 2.0;
  EXPECT_FALSE(validate_take(take));
  take.poses[1].torso = Quat::Identity();
  take.poses[0].r_knee_flex = std::nan("");
  EXPECT_FALSE(validate_take(take));
  take.poses.pop_back();
  EXPECT_FALSE(validate_take(take));
  EXPECT_FALSE(write_take(take, std::filesystem::temp_directory_path() / "ps_bad.take.csv"));
}

TEST(TakeFile, ReadsAValidTakeWithCommentsBomCrlfAndSpaces) {
  std::string text = "\xEF\xBB\xBF# recorded on stage\r\n# second comment\r\n" + kHeader + "\r\n" +
                     "# a comment between samples\r\n" + "0.0, 2, 0, 0, 0 ,10,20,30,40,-10,-20,-30,-40,5,6,7,8,9,+10\r\n" +
                     "\r\n" + "0.02,0,0,0.5,0,1e2,-720,0,0,0,0,0,0,0,0,0,0,0,-1.5\r\n";
  auto take = parse_take(text, "x.take.csv");
  ASSERT_TRUE(take) << take.error().describe();
  ASSERT_EQ(take->samples(), 2);
  EXPECT_EQ(take->times_s[1], 0.02);
  EXPECT_TRUE(take->poses[0].torso.isApprox(Quat::Identity()));
  EXPECT_TRUE(take->poses[1].torso.isApprox(Quat(0, 0, 1, 0)));
  EXPECT_EQ(take->poses[0].l_shoulder_abd, 10);
  EXPECT_EQ(take->poses[0].r_knee_flex, 10);
  EXPECT_EQ(take->poses[0].l_hip_flex, 5);
  EXPECT_EQ(take->poses[1].l_shoulder_abd, 100);
  EXPECT_EQ(take->poses[1].l_shoulder_flex, -720);  // any real angle
  EXPECT_EQ(take->poses[1].r_knee_flex, -1.5);
  EXPECT_EQ(take->source, "x.take.csv");
}

TEST(TakeFile, NegativeStartTimesAndHugeQuaternionsAreFine) {
  auto take = parse_take(kHeader + "\n" + sample(-1.0, "1e300,1e300,0,0") + sample(-0.5), "x.take.csv");
  ASSERT_TRUE(take) << take.error().describe();
  EXPECT_NEAR(take->poses[0].torso.w(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(take->poses[0].torso.x(), std::sqrt(0.5), 1e-12);
}

TEST(TakeFile, WriteThenReadGivesTheSameTake) {
  std::mt19937 random(3);
  std::uniform_real_distribution<double> angle(-400, 400), unit(-1, 1);
  Take take;
  double t = 0.25;
  for (int i = 0; i < 50; ++i) {
    t += 0.001 + (unit(random) + 1.0) / 60.0;
    PuppetPose pose;
    pose.torso = Quat(unit(random), unit(random), unit(random), unit(random)).normalized();
    for (int k = 0; k < kPuppetAngleCount; ++k) puppet_angle(pose, k) = angle(random);
    take.times_s.push_back(t);
    take.poses.push_back(pose);
  }
  const auto path = std::filesystem::temp_directory_path() / "ps_puppet_roundtrip.take.csv";
  ASSERT_TRUE(write_take(take, path));
  auto back = read_take(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(back) << back.error().describe();
  ASSERT_EQ(back->samples(), take.samples());
  for (int i = 0; i < take.samples(); ++i) {
    EXPECT_EQ(back->times_s[i], take.times_s[i]);
    EXPECT_LT((back->poses[i].torso.coeffs() - take.poses[i].torso.coeffs()).norm(), 1e-15);
    for (int k = 0; k < kPuppetAngleCount; ++k) {
      EXPECT_EQ(puppet_angle(back->poses[i], k), puppet_angle(take.poses[i], k));
    }
  }
  EXPECT_EQ(format_take(*back).substr(0, kHeader.size() + 1), kHeader + "\n");
}

// A recorder's gaps are written as comment lines just before the sample that ends
// each, so the file still reads back sample for sample.
TEST(TakeFile, GapsAreMarkedAsCommentsBeforeTheSampleAfterThem) {
  Take take;
  for (const double t : {0.0, 0.02, 0.04, 1.59, 1.61, 2.5}) {
    take.times_s.push_back(t);
    take.poses.push_back(PuppetPose{});
  }
  take.gaps = {{0.04, 1.59}, {1.61, 2.5}};
  const std::string text = format_take(take);
  const auto first = text.find("# gap: no samples for 1.550 s, from 0.040 s to 1.590 s");
  const auto second = text.find("# gap: no samples for 0.890 s, from 1.610 s to 2.500 s");
  ASSERT_NE(first, std::string::npos) << text;
  ASSERT_NE(second, std::string::npos) << text;
  EXPECT_LT(text.find("\n0.04,"), first);
  EXPECT_EQ(text.find("\n1.59,"), text.find('\n', first));
  EXPECT_EQ(text.find("\n2.5,"), text.find('\n', second));
  auto back = parse_take(text, "gaps.take.csv");
  ASSERT_TRUE(back) << back.error().describe();
  EXPECT_EQ(back->times_s, take.times_s);
}

TEST(TakeFile, ReadingAMissingFileIsAnIoError) {
  auto take = read_take("/nonexistent/folder/x.take.csv");
  ASSERT_FALSE(take);
  EXPECT_EQ(take.error().kind, ErrorKind::io);
}

}  // namespace
}  // namespace ps
