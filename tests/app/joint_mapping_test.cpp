// A rig whose joint names nothing recognises, imported with a mapping file: the mapping
// is stored with its skeleton and honoured on every later path (segmentation, groups,
// take and example queries, the command line), giving the original's features.
#include <climits>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/import.hpp"
#include "app/query.hpp"
#include "behaviour_take.hpp"
#include "cli/run_cli.hpp"
#include "core/file.hpp"
#include "io/motion_file.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

constexpr const char* kSource = "bvh-daz/13/13_11.bvh";

// The staged file with every joint renamed "J<n>" (n its order in the file), and the
// mapping that names the original's feature joints by their new names.
struct RenamedRig {
  std::filesystem::path bvh, mapping;
};

RenamedRig write_renamed_rig(const std::filesystem::path& dir) {
  auto text = read_file(test::cmu(kSource));
  EXPECT_TRUE(text);
  std::istringstream lines(*text);
  std::ostringstream out;
  const std::regex joint_line(R"(^(\s*)(ROOT|JOINT)\s+(\S+)\s*$)");
  std::map<std::string, std::string> renamed;
  int count = 0;
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::smatch m;
    if (std::regex_match(line, m, joint_line)) {
      const std::string name = "J" + std::to_string(count++);
      renamed[m[3]] = name;
      out << m[1] << m[2] << ' ' << name << '\n';
    } else {
      out << line << '\n';
    }
  }
  auto original = read_motion(test::cmu(kSource));
  EXPECT_TRUE(original);
  auto map = map_feature_joints(*original->skeleton);
  EXPECT_TRUE(map);
  nlohmann::json mapping;
  mapping["root"] = renamed.at(original->skeleton->joint_name(map->root));
  for (int j = 0; j < kFeatureJointCount; ++j) {
    if (j == static_cast<int>(FeatureJoint::head) && map->head_is_neck) continue;
    mapping[std::string(feature_joint_name(j))] = renamed.at(original->skeleton->joint_name(map->joints[j]));
  }
  RenamedRig rig{dir / "rig" / "13_11_renamed.bvh", dir / "rig-map.json"};
  std::filesystem::create_directories(rig.bvh.parent_path());
  std::ofstream(rig.bvh) << out.str();
  std::ofstream(rig.mapping) << mapping.dump(2);
  return rig;
}

class JointMappingTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!std::filesystem::exists(test::cmu(kSource))) return;
    dir_ = std::filesystem::temp_directory_path() / ("ps_mapping_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_ / "original");
    std::filesystem::copy_file(test::cmu(kSource), dir_ / "original" / "13_11.bvh");
    rig_ = write_renamed_rig(dir_);
  }
  static void TearDownTestSuite() {
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  void SetUp() override {
    if (dir_.empty()) GTEST_SKIP() << "staged data missing: " << test::cmu(kSource);
  }

  static Expected<ImportReport> import(const std::filesystem::path& input, const std::string& db,
                                       const JointMapping* mapping) {
    ImportSettings settings;
    settings.inputs = {input};
    settings.db = dir_ / db;
    settings.mapping = mapping;
    settings.jobs = 1;
    return run_import(settings, nullptr);
  }
  static LoadedIndex load(const std::string& db) {
    auto index = Index::open(dir_ / db, false);
    EXPECT_TRUE(index) << index.error().describe();
    auto loaded = load_index(*index, RetrievalSettings{});
    EXPECT_TRUE(loaded) << loaded.error().describe();
    return std::move(*loaded);
  }

  static inline std::filesystem::path dir_;
  static inline RenamedRig rig_;
};

TEST_F(JointMappingTest, WithoutTheMapTheRigIsUnsupportedAndSkipped) {
  const auto report = import(rig_.bvh.parent_path(), "unmapped.db", nullptr);
  ASSERT_TRUE(report) << report.error().describe();
  EXPECT_EQ(report->imported, 0);
  ASSERT_EQ(report->failed, 1);
  EXPECT_EQ(report->errors.front().kind, ErrorKind::unsupported);
}

TEST_F(JointMappingTest, ImportWithTheMapGivesTheOriginalsBehavioursAndFeatures) {
  auto mapping = read_joint_mapping(rig_.mapping);
  ASSERT_TRUE(mapping) << mapping.error().describe();
  const auto renamed = import(rig_.bvh.parent_path(), "renamed.db", &*mapping);
  ASSERT_TRUE(renamed) << renamed.error().describe();
  ASSERT_EQ(renamed->imported, 1) << (renamed->errors.empty() ? "" : renamed->errors.front().describe());
  const auto original = import(dir_ / "original", "original.db", nullptr);
  ASSERT_TRUE(original);
  ASSERT_EQ(original->imported, 1);

  const LoadedIndex a = load("renamed.db"), b = load("original.db");
  // Segmentation saw the same features, so the same cuts.
  ASSERT_EQ(a.behaviors.size(), b.behaviors.size());
  for (std::size_t i = 0; i < a.behaviors.size(); ++i) {
    EXPECT_EQ(a.behaviors[i].start_frame, b.behaviors[i].start_frame);
    EXPECT_EQ(a.behaviors[i].end_frame, b.behaviors[i].end_frame);
    EXPECT_LT((a.set->model(static_cast<int>(i)).features - b.set->model(static_cast<int>(i)).features)
                  .cwiseAbs().maxCoeff(),
              1e-6f);
  }
  // The mapping is stored with the skeleton and builds the query state.
  auto index = Index::open(dir_ / "renamed.db", false);
  ASSERT_TRUE(index);
  auto skeletons = index->skeletons();
  ASSERT_TRUE(skeletons);
  ASSERT_EQ(skeletons->size(), 1u);
  auto stored = skeleton_from_json(skeletons->front().definition);
  ASSERT_TRUE(stored);
  EXPECT_EQ(stored->mapping, *mapping);
  ASSERT_TRUE(a.query_skeleton) << (a.query_skeleton_error ? a.query_skeleton_error->describe() : "");

  // A take of a behaviour retargets onto the renamed rig as onto the original.
  const auto& target = b.behaviors[b.behaviors.size() / 2];
  const auto take = test::take_of(target);
  ASSERT_TRUE(take) << take.error().describe();
  const auto fa = take_features(a, *take), fb = take_features(b, *take);
  ASSERT_TRUE(fa) << fa.error().describe();
  ASSERT_TRUE(fb);
  EXPECT_LT((*fa - *fb).cwiseAbs().maxCoeff(), 1e-5f);
  QuerySettings settings;
  const auto hits_a = run_take_query(a, *take, settings), hits_b = run_take_query(b, *take, settings);
  ASSERT_TRUE(hits_a) << hits_a.error().describe();
  ASSERT_TRUE(hits_b);
  ASSERT_EQ(hits_a->size(), hits_b->size());
  for (std::size_t i = 0; i < hits_a->size(); ++i) {
    EXPECT_EQ((*hits_a)[i].behavior.start_frame, (*hits_b)[i].behavior.start_frame);
  }

  // An example clip of the rig maps by the stored mapping, without --map.
  const auto& first = a.behaviors.front();
  const auto example = example_features(a, rig_.bvh, std::pair{first.start_frame, first.end_frame});
  ASSERT_TRUE(example) << example.error().describe();
  const auto found = run_query(a, *example, settings);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->front().behavior.id, first.id);
}

TEST_F(JointMappingTest, TheCommandLineImportsWithMapAndQueriesWithoutIt) {
  const std::string db = (dir_ / "cli.db").string();
  const CliRun imported = run("import -q --db " + db + " " + rig_.bvh.string() + " --map " + rig_.mapping.string());
  ASSERT_EQ(imported.status, 0) << imported.err;
  const CliRun query = run("query --db " + db + " --example " + rig_.bvh.string() + " --range 0:240 --json");
  ASSERT_EQ(query.status, 0) << query.err;
  const auto hits = nlohmann::json::parse(query.out);
  ASSERT_FALSE(hits.empty());
  EXPECT_EQ(hits.front()["clip"].get<std::string>(), std::filesystem::absolute(rig_.bvh).lexically_normal().string());
  // A range past the clip's end names its length, not INT_MAX.
  const CliRun past = run("query --db " + db + " --example " + rig_.bvh.string() + " --range 100:99999");
  EXPECT_EQ(past.status, 2);
  EXPECT_EQ(past.err.find("2147483647"), std::string::npos) << past.err;
  EXPECT_NE(past.err.find("outside the clip's"), std::string::npos) << past.err;
}

}  // namespace
}  // namespace ps
