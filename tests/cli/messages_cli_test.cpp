// The messages a new user meets first: a bad --range, a missing motion file.
#include <gtest/gtest.h>

#include "cli/cli_with_index.hpp"

namespace ps::test {
namespace {

TEST_F(CliWithIndex, RangeMessagesSayWhatIsWrong) {
  const std::string out = (dir_ / "o.bvh").string();
  // START after END: said so, whether or not the clip's length is known.
  const CliRun convert = run("convert " + cmu_path("asf-amc/14/14_06.amc") + " " + out + " --range 960:600");
  EXPECT_EQ(convert.status, 2);
  EXPECT_NE(convert.err.find("960:600: START must be before END"), std::string::npos) << convert.err;
  EXPECT_EQ(convert.err.find("outside"), std::string::npos) << convert.err;
  const std::string db = index_14_06();
  const CliRun query = run("query --db " + db + " --example " + cmu_path("asf-amc/14/14_06.amc") + " --range 960:600");
  EXPECT_EQ(query.status, 2);
  EXPECT_NE(query.err.find("START must be before END"), std::string::npos) << query.err;
  EXPECT_EQ(query.err.find("2147483647"), std::string::npos) << query.err;
  // Past the end of a clip whose length is known: the clip's frames are named.
  const CliRun past = run("convert " + cmu_path("asf-amc/14/14_06.amc") + " " + out + " --range 0:6000");
  EXPECT_EQ(past.status, 2);
  EXPECT_NE(past.err.find("0:5357"), std::string::npos) << past.err;
  const CliRun negative = run("convert " + cmu_path("asf-amc/14/14_06.amc") + " " + out + " --range=-5:10");
  EXPECT_EQ(negative.status, 2);
  EXPECT_NE(negative.err.find("START must be 0 or more"), std::string::npos) << negative.err;
  EXPECT_FALSE(fs::exists(out));
}

// A missing AMC is "no such file" (naming it), not a missing skeleton: beside its
// ASF, alone in a folder, or with --asf, for info, convert and query --example.
// A behaviour queried with its own span is first under both measures of the default
// fusion, distance 0: the table prints its score as 0.0000, never -0.0000.
TEST_F(CliWithIndex, APerfectMatchPrintsAScoreOfZero) {
  const std::string db = index_14_06();
  const CliRun json = run("query --db " + db + " --example " + cmu_path("asf-amc/14/14_06.amc") + " --json --top 1");
  ASSERT_EQ(json.status, 0) << json.err;
  const auto first = nlohmann::json::parse(json.out).at(0);
  const std::string span = std::to_string(first["start_frame"].get<int>()) + ":" + std::to_string(first["end_frame"].get<int>());
  for (const char* method : {"fuse-dtw-msm", "fuse-dspm-msm"}) {
    const CliRun table = run("query --db " + db + " --example " + cmu_path("asf-amc/14/14_06.amc") + " --range " + span +
                             " --top 1 --method " + method);
    ASSERT_EQ(table.status, 0) << table.err;
    EXPECT_NE(table.out.find(" 0.0000 "), std::string::npos) << method << "\n" << table.out;
    EXPECT_EQ(table.out.find("-0.0000"), std::string::npos) << method << "\n" << table.out;
  }
}

TEST_F(CliWithIndex, AMissingMotionFileIsNamedAsMissing) {
  const std::string beside_asf = cmu_path("asf-amc/14/14_99.amc");
  const std::string alone = (dir_ / "missing.amc").string();
  for (const std::string& command :
       {"info " + alone, "info " + beside_asf, "info --asf " + cmu_path("asf-amc/14/14.asf") + " " + alone,
        "convert " + alone + " " + (dir_ / "o.bvh").string(), "info " + (dir_ / "missing.bvh").string()}) {
    const CliRun r = run(command);
    EXPECT_EQ(r.status, 4) << command << ": " << r.err;
    EXPECT_NE(r.err.find("no such file"), std::string::npos) << command << ": " << r.err;
    EXPECT_EQ(r.err.find("skeleton"), std::string::npos) << command << ": " << r.err;
  }
  EXPECT_NE(run("info " + alone).err.find(alone + ": no such file"), std::string::npos);
  const std::string db = index_14_06();
  const CliRun query = run("query --db " + db + " --example " + alone);
  EXPECT_EQ(query.status, 4) << query.err;
  EXPECT_NE(query.err.find(alone + ": no such file"), std::string::npos) << query.err;
}

}  // namespace
}  // namespace ps::test
