// `puppetsearch export`: behaviours of an index of real CMU data as BVH files named
// after clip and span, re-read with the BVH reader; refusals before anything is written.
#include <gtest/gtest.h>

#include <algorithm>

#include "io/bvh.hpp"
#include "io/motion_file.hpp"

#include "cli/cli_with_index.hpp"

namespace ps::test {
namespace {

std::string file_name(const nlohmann::json& b) {
  return fs::path(b["clip"].get<std::string>()).stem().string() + "_" + std::to_string(b["start_frame"].get<int>()) +
         "-" + std::to_string(b["end_frame"].get<int>()) + ".bvh";
}

TEST_F(CliWithIndex, ExportWritesBehavioursAsBvhNamedAfterClipAndSpan) {
  const std::string db = index_14_06();
  const auto all = behaviors(db);
  ASSERT_GE(all.size(), 3u);
  const auto& first = all[1];
  const auto& second = all[all.size() - 1];
  const fs::path out = dir_ / "new" / "folder";  // created
  const CliRun exported = run("export --db " + db + " " + std::to_string(first["id"].get<int>()) + " " +
                              std::to_string(second["id"].get<int>()) + " -o " + out.string());
  ASSERT_EQ(exported.status, 0) << exported.err;

  auto source = read_motion(cmu_path("asf-amc/14/14_06.amc"));
  ASSERT_TRUE(source) << source.error().describe();
  int lines = 0;
  for (const auto* b : {&first, &second}) {
    const fs::path path = out / file_name(*b);
    ASSERT_TRUE(fs::exists(path)) << path;
    EXPECT_NE(exported.out.find("wrote " + path.string()), std::string::npos) << exported.out;
    ++lines;
    auto back = read_bvh(path);
    ASSERT_TRUE(back) << back.error().describe();
    const int start = (*b)["start_frame"].get<int>();
    const int end = (*b)["end_frame"].get<int>();
    EXPECT_EQ(back->frames, end - start);
    EXPECT_DOUBLE_EQ(back->fps, 120.0);
    EXPECT_EQ(back->joint_count(), source->joint_count());
    // The first frame is the source's frame `start`: root rotation and position.
    EXPECT_LT(back->frame_rotations(0)[0].angularDistance(source->frame_rotations(start)[0]), 1e-4);
    EXPECT_LT(back->frame_rotations(back->frames - 1)[0].angularDistance(source->frame_rotations(end - 1)[0]),
              1e-4);
    EXPECT_LT((back->frame_translations(0)[0] - source->frame_translations(start)[0]).norm(), 1e-4);
  }
  EXPECT_EQ(std::count(exported.out.begin(), exported.out.end(), '\n'), lines) << exported.out;

  // Again without --force: refused (usage), nothing touched; with --force: written.
  const auto before = fs::last_write_time(out / file_name(first));
  const CliRun again = run("export --db " + db + " " + std::to_string(first["id"].get<int>()) + " -o " + out.string());
  EXPECT_EQ(again.status, 2) << again.err;
  EXPECT_NE(again.err.find(file_name(first)), std::string::npos) << again.err;
  EXPECT_NE(again.err.find("--force"), std::string::npos) << again.err;
  EXPECT_EQ(fs::last_write_time(out / file_name(first)), before);
  EXPECT_EQ(run("export --db " + db + " " + std::to_string(first["id"].get<int>()) + " -o " + out.string() +
                " --force")
                .status,
            0);
}

TEST_F(CliWithIndex, ExportRefusesAnUnknownIdBeforeWritingAnything) {
  const std::string db = index_14_06();
  const auto all = behaviors(db);
  ASSERT_FALSE(all.empty());
  const fs::path out = dir_ / "out";
  const CliRun r = run("export --db " + db + " " + std::to_string(all[0]["id"].get<int>()) + " 99999 -o " +
                       out.string());
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("99999"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));  // not even the folder
  EXPECT_EQ(r.out, "");

  const CliRun help = run("export --help");
  EXPECT_EQ(help.status, 0);
  for (const char* word : {"--db", "--force", "-o", "14_06_490-1070.bvh", "exclusive"}) {
    EXPECT_NE(help.out.find(word), std::string::npos) << word << "\n" << help.out;
  }
}

TEST_F(CliWithIndex, ExportNamesAMissingSourceFile) {
  // An index of a copy of the clip, then the copy goes away.
  const fs::path copy = dir_ / "clips";
  fs::create_directories(copy);
  fs::copy_file(cmu_path("asf-amc/14/14.asf"), copy / "14.asf");
  fs::copy_file(cmu_path("asf-amc/14/14_06.amc"), copy / "14_06.amc");
  const std::string db = (dir_ / "index.db").string();
  ASSERT_EQ(run("import -q --db " + db + " " + (copy / "14_06.amc").string()).status, 0);
  fs::remove(copy / "14_06.amc");
  const auto all = behaviors(db);
  ASSERT_FALSE(all.empty());
  const CliRun r = run("export --db " + db + " " + std::to_string(all[0]["id"].get<int>()) + " -o " +
                       (dir_ / "out").string());
  EXPECT_EQ(r.status, 4) << r.err;
  EXPECT_NE(r.err.find((copy / "14_06.amc").string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no such file"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

}  // namespace
}  // namespace ps::test
