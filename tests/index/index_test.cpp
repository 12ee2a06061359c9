// The index on real data: import, re-import, replacement, rebuild, foreign files,
// and the schema version.
#include <gtest/gtest.h>

#include <filesystem>

#include "app/import.hpp"
#include "core/file.hpp"
#include "index/index.hpp"
#include "index_checks.hpp"
#include "support/scratch_dir.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

class IndexTest : public ::testing::Test {
 protected:
  ImportReport import(const std::vector<std::filesystem::path>& inputs, bool rebuild = false) {
    ImportSettings settings;
    settings.inputs = inputs;
    settings.db = dir_ / "index.db";
    settings.descriptions = test::cmu("index.tsv");
    settings.rebuild = rebuild;
    settings.jobs = 2;
    auto report = run_import(settings, nullptr);
    EXPECT_TRUE(report) << (report ? "" : report.error().describe());
    return report ? *report : ImportReport{};
  }

  test::ScratchDir scratch_{"index"};
  const std::filesystem::path dir_ = scratch_.path();
};

TEST_F(IndexTest, ForeignAndCorruptFilesGetClearErrors) {
  ASSERT_TRUE(write_file_atomic(dir_ / "text.db", "this is not a database, just some text\n"));
  const auto text = Index::open(dir_ / "text.db", false);
  ASSERT_FALSE(text);
  EXPECT_EQ(text.error().kind, ErrorKind::bad_input);
  EXPECT_NE(text.error().message.find("not an index"), std::string::npos) << text.error().message;

  {  // an SQLite database of some other program
    auto db = sql::Database::open(dir_ / "other.db", sql::Database::Mode::read_write_create);
    ASSERT_TRUE(db);
    ASSERT_TRUE(db->exec("CREATE TABLE songs(title TEXT)"));
  }
  const auto other = Index::open(dir_ / "other.db", true);
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().message.find("not a puppetsearch index"), std::string::npos);

  const auto missing = Index::open(dir_ / "missing.db", false);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().kind, ErrorKind::io);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "missing.db"));

  // A database from a newer schema version.
  ASSERT_TRUE(create_index(dir_ / "newer.db", 30.0));
  {
    auto db = sql::Database::open(dir_ / "newer.db", sql::Database::Mode::read_write_create);
    ASSERT_TRUE(db->exec("PRAGMA user_version = 99"));
  }
  const auto newer = Index::open(dir_ / "newer.db", false);
  ASSERT_FALSE(newer);
  EXPECT_EQ(newer.error().kind, ErrorKind::unsupported);
  EXPECT_NE(newer.error().message.find("newer"), std::string::npos);

  // Half a real index: truncated in the middle.
  import({test::cmu("asf-amc/02")});
  auto bytes = read_file(dir_ / "index.db");
  ASSERT_TRUE(bytes);
  ASSERT_TRUE(write_file_atomic(dir_ / "cut.db", std::string_view(*bytes).substr(0, bytes->size() / 2)));
  const auto cut = Index::open(dir_ / "cut.db", false);
  if (cut) {  // the header survived: reading must then fail cleanly, not crash
    const auto behaviors = cut->behaviors();
    const auto check = test::check_index(dir_ / "cut.db");
    EXPECT_FALSE(behaviors.has_value() && check.empty()) << "a truncated index looked whole";
  }
}

TEST_F(IndexTest, ImportStoresWholeClipsAndReimportIsANoOp) {
  const auto first = import({test::cmu("asf-amc/02"), test::cmu("asf-amc/10"), test::cmu("bvh-daz/03")});
  EXPECT_EQ(first.files, 8);
  EXPECT_EQ(first.imported, 8);
  EXPECT_EQ(first.failed, 0);
  EXPECT_EQ(test::check_index(dir_ / "index.db"), "");
  auto index = Index::open(dir_ / "index.db", false);
  ASSERT_TRUE(index);
  const auto before = index->behaviors();
  ASSERT_TRUE(before);
  ASSERT_EQ(static_cast<int>(before->size()), first.behaviors);
  EXPECT_EQ((*before)[0].description, "walk");  // 02_01 in CMU's index
  const auto data = index->behavior_data((*before)[0].id);
  ASSERT_TRUE(data) << data.error().describe();
  EXPECT_EQ(data->features.cols(), 42);
  // 30 Hz index frames for the behaviour's span of the 120 Hz source.
  const int span = (*before)[0].end_frame - (*before)[0].start_frame;
  EXPECT_NEAR(static_cast<double>(data->features.rows()), span / 4.0, 1.0);
  EXPECT_EQ(data->pca.components(), 10);
  EXPECT_EQ(data->velocity_histogram.size(), 42);
  EXPECT_GT(data->velocity_histogram.sum(), 0.0f);
  ASSERT_TRUE(index->close());

  const auto again = import({test::cmu("asf-amc/02"), test::cmu("asf-amc/10"), test::cmu("bvh-daz/03")});
  EXPECT_EQ(again.imported, 0);
  EXPECT_EQ(again.skipped, 8);
  auto reopened = Index::open(dir_ / "index.db", false);
  const auto after = reopened->behaviors();
  ASSERT_TRUE(after);
  ASSERT_EQ(after->size(), before->size());
  for (std::size_t i = 0; i < after->size(); ++i) {
    EXPECT_EQ((*after)[i].id, (*before)[i].id);
    EXPECT_EQ((*after)[i].start_frame, (*before)[i].start_frame);
  }
  const auto stats = reopened->stats();
  ASSERT_TRUE(stats);
  EXPECT_EQ(stats->clips, 8);
  EXPECT_LE(stats->file_bytes, 2 * stats->feature_bytes + 256 * 1024);
}

TEST_F(IndexTest, ChangedFileIsReplacedAndRebuildKeepsIds) {
  const auto source = dir_ / "clips";
  std::filesystem::create_directories(source);
  std::filesystem::copy_file(test::cmu("asf-amc/10/10.asf"), source / "10.asf");
  std::filesystem::copy_file(test::cmu("asf-amc/10/10_04.amc"), source / "10_04.amc");
  std::filesystem::copy_file(test::cmu("asf-amc/02/02.asf"), source / "02.asf");
  std::filesystem::copy_file(test::cmu("asf-amc/02/02_01.amc"), source / "02_01.amc");
  EXPECT_EQ(import({source}).imported, 2);

  // Drop the last 100 frames of 10_04 (each AMC frame is its number + 29 lines).
  auto text = read_file(source / "10_04.amc");
  ASSERT_TRUE(text);
  std::string cut = *text;
  for (int frame = 0; frame < 100; ++frame) {
    const auto root_line = cut.rfind("\nroot ");
    cut = cut.substr(0, cut.rfind('\n', root_line - 1) + 1);
  }
  ASSERT_TRUE(write_file_atomic(source / "10_04.amc", cut));
  const auto changed = import({source});
  EXPECT_EQ(changed.imported, 1);
  EXPECT_EQ(changed.skipped, 1);
  EXPECT_EQ(test::check_index(dir_ / "index.db"), "");
  auto index = Index::open(dir_ / "index.db", false);
  const auto clips = index->clips();
  ASSERT_TRUE(clips);
  ASSERT_EQ(clips->size(), 2u);
  for (const auto& clip : *clips) {
    if (clip.path.find("10_04") != std::string::npos) {
      EXPECT_EQ(clip.frames, 549 - 100);
    }
  }
  const auto before = index->behaviors();
  ASSERT_TRUE(index->close());

  const auto rebuilt = import({source}, true);
  EXPECT_EQ(rebuilt.imported, 2);
  auto fresh = Index::open(dir_ / "index.db", false);
  const auto after = fresh->behaviors();
  ASSERT_TRUE(after);
  ASSERT_EQ(after->size(), before->size());
  // Rebuilt in path order: 02_01 first, whatever the order of the earlier imports.
  EXPECT_NE((*after)[0].clip.find("02_01"), std::string::npos);
  int leftovers = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
    leftovers += entry.path().filename().string().find(".rebuild") != std::string::npos ? 1 : 0;
  }
  EXPECT_EQ(leftovers, 0);
}

TEST_F(IndexTest, UnwritableLocationFailsCleanly) {
  ImportSettings settings;
  settings.inputs = {test::cmu("asf-amc/02")};
  settings.db = "/proc/puppetsearch-test.db";  // not creatable, even as root
  const auto report = run_import(settings, nullptr);
  ASSERT_FALSE(report);
  EXPECT_EQ(report.error().kind, ErrorKind::io);
  EXPECT_NE(report.error().describe().find("puppetsearch-test.db"), std::string::npos);
}

TEST_F(IndexTest, BadFilesAreReportedAndSkipped) {
  const auto source = dir_ / "mixed";
  std::filesystem::create_directories(source);
  std::filesystem::copy_file(test::cmu("bvh-daz/03/03_01.bvh"), source / "03_01.bvh");
  ASSERT_TRUE(write_file_atomic(source / "broken.bvh", "HIERARCHY\nROOT hip\n{\n OFFSET 0 0\n"));
  ImportSettings settings;
  settings.inputs = {source};
  settings.db = dir_ / "index.db";
  const auto report = run_import(settings, nullptr);
  ASSERT_TRUE(report);
  EXPECT_EQ(report->imported, 1);
  EXPECT_EQ(report->failed, 1);
  ASSERT_EQ(report->errors.size(), 1u);
  EXPECT_NE(report->errors[0].describe().find("broken.bvh:"), std::string::npos)
      << report->errors[0].describe();
}

TEST_F(IndexTest, AllStagedAmcClipsSegmentAtThePapersDensity) {
  const auto report = import({test::cmu("asf-amc")});
  EXPECT_EQ(report.imported, 111);
  // The paper: 269 behaviours in 932 s of subject 14 (one per 3.5 s); the staged
  // 699 s should give roughly 150 to 280.
  EXPECT_GE(report.behaviors, 150);
  EXPECT_LE(report.behaviors, 280);
  auto index = Index::open(dir_ / "index.db", false);
  const auto behaviors = index->behaviors();
  ASSERT_TRUE(behaviors);
  double shortest = 1e9;
  for (const auto& b : *behaviors) shortest = std::min(shortest, b.duration_s());
  EXPECT_GE(shortest, 0.5);
  EXPECT_EQ(test::check_index(dir_ / "index.db"), "");
  std::cout << "[ staged AMC ] " << report.behaviors << " behaviours, shortest " << shortest
            << " s\n";
}

}  // namespace
}  // namespace ps
