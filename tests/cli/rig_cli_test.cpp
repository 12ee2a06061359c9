// Rigs named as other tools name them, from the command line: `info` says how each
// feature joint was found, `import` takes them with no mapping file, and a skeleton
// that is not a humanoid is exit 5 with the nearest candidates.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli/run_cli.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

constexpr const char* kSource = "bvh-daz/13/13_11.bvh";

// The staged BVH with its joints renamed by `rename` (others kept, or numbered).
std::string renamed_bvh(const std::map<std::string, std::string>& rename, bool number_others) {
  auto text = read_file(test::cmu(kSource));
  EXPECT_TRUE(text);
  std::istringstream lines(*text);
  std::ostringstream out;
  const std::regex joint_line(R"(^(\s*)(ROOT|JOINT)\s+(\S+)\s*$)");
  int count = 0;
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::smatch m;
    if (std::regex_match(line, m, joint_line)) {
      const auto it = rename.find(m[3]);
      const std::string name = it != rename.end() ? it->second
                               : number_others    ? "J" + std::to_string(count)
                                                  : std::string(m[3]);
      ++count;
      out << m[1] << m[2] << ' ' << name << '\n';
    } else {
      out << line << '\n';
    }
  }
  return out.str();
}

class RigCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("ps_rig_cli_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_ / "unreal");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(RigCli, AnUnrealNamedRigImportsWithNoMapAndInfoSaysHow) {
  const std::map<std::string, std::string> unreal = {
      {"hip", "pelvis"},        {"abdomen", "spine_01"},  {"chest", "spine_03"},
      {"neck", "neck_01"},      {"head", "head"},         {"lCollar", "clavicle_l"},
      {"lShldr", "upperarm_l"}, {"lForeArm", "lowerarm_l"}, {"lHand", "hand_l"},
      {"rCollar", "clavicle_r"}, {"rShldr", "upperarm_r"}, {"rForeArm", "lowerarm_r"},
      {"rHand", "hand_r"},      {"lThigh", "thigh_l"},    {"lShin", "calf_l"},
      {"lFoot", "foot_l"},      {"rThigh", "thigh_r"},    {"rShin", "calf_r"},
      {"rFoot", "foot_r"}};
  const auto file = dir_ / "unreal" / "13_11_unreal.bvh";
  std::ofstream(file) << renamed_bvh(unreal, false);

  const CliRun info = run("info " + file.string());
  ASSERT_EQ(info.status, 0) << info.err;
  EXPECT_NE(info.out.find("name 'lowerarm_l' (left forearm)"), std::string::npos) << info.out;
  const CliRun json = run("info --json " + file.string());
  ASSERT_EQ(json.status, 0) << json.err;
  const auto parsed = nlohmann::json::parse(json.out);
  EXPECT_EQ(parsed["feature_joints"]["right_knee"], "calf_r");
  EXPECT_EQ(parsed["feature_joints_found_by"]["right_knee"], "name 'calf_r' (right shin)");

  const auto db = (dir_ / "unreal.db").string();
  const CliRun import = run("import --db " + db + " " + (dir_ / "unreal").string());
  ASSERT_EQ(import.status, 0) << import.err;
  EXPECT_NE(import.err.find("1 imported"), std::string::npos) << import.err;
  const CliRun query = run("query --db " + db + " --example " + file.string() + " --range 0:200 --json");
  ASSERT_EQ(query.status, 0) << query.err;
  const auto hits = nlohmann::json::parse(query.out);
  ASSERT_TRUE(hits.is_array() && !hits.empty()) << query.out;
  EXPECT_NE(hits[0]["clip"].get<std::string>().find("13_11_unreal.bvh"), std::string::npos);
  EXPECT_LT(hits[0]["start_frame"].get<int>(), 200);  // the example's own span ranks first
}

TEST_F(RigCli, ANonHumanoidIsExitFiveWithTheNearestCandidates) {
  const auto file = dir_ / "numbered.bvh";
  std::ofstream(file) << renamed_bvh({{"lHand", "Wrst_Lf"}}, true);
  const CliRun info = run("info " + file.string());
  EXPECT_EQ(info.status, 5) << info.err;
  EXPECT_NE(info.err.find("not a humanoid"), std::string::npos) << info.err;
  EXPECT_NE(info.err.find("left_hand (nearest: 'Wrst_Lf'"), std::string::npos) << info.err;
  EXPECT_NE(info.err.find("numbered.bvh"), std::string::npos) << info.err;
  const CliRun import = run("import --db " + (dir_ / "n.db").string() + " " + file.string());
  EXPECT_NE(import.status, 0);
  EXPECT_NE(import.err.find("not a humanoid"), std::string::npos) << import.err;
}

}  // namespace
}  // namespace ps
