// GP-LVM end to end on real data: `import --gplvm` trains one model per behaviour
// and stores it, a second import trains none, a changed clip only its own; every
// sampled behaviour queried by example ranks itself first (or within 2% of a twin)
// under sm-gplvm and dspm-gplvm; an index without models, or an old (version 1) index once migrated,
// says to re-import with --gplvm.
#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include <unistd.h>

#include "app/import.hpp"
#include "app/query.hpp"
#include "cli/run_cli.hpp"
#include "index/sqlite.hpp"
#include "retrieval/settings.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

class GplvmQueryTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("ps_gplvm_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_ / "clips");
    // Subject 14 (the paper's) and three other subjects' walking, running, jumping.
    for (const char* name : {"14/14_06", "14/14_14", "02/02_01", "02/02_03", "09/09_11", "10/10_04"}) {
      const auto amc = test::cmu(std::string("asf-amc/") + name + ".amc");
      const auto stem = amc.stem().string();
      std::filesystem::copy_file(amc, dir_ / "clips" / (stem + ".amc"));
      std::filesystem::copy_file(amc.parent_path() / (stem.substr(0, stem.find('_')) + ".asf"),
                                 dir_ / "clips" / (stem.substr(0, stem.find('_')) + ".asf"),
                                 std::filesystem::copy_options::skip_existing);
    }
    ImportSettings settings;
    settings.inputs = {dir_ / "clips"};
    settings.db = dir_ / "index.db";
    settings.descriptions = test::cmu("index.tsv");
    settings.gplvm = true;
    settings.jobs = 2;
    const auto report = run_import(settings, nullptr);
    ASSERT_TRUE(report) << report.error().describe();
    ASSERT_EQ(report->failed, 0);
    first_trained_ = report->gplvm_trained;
    first_behaviors_ = report->behaviors;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }

  static LoadedIndex load(const std::filesystem::path& db) {
    auto index = Index::open(db, false);
    EXPECT_TRUE(index) << index.error().describe();
    auto loaded = load_index(*index, RetrievalSettings{});
    EXPECT_TRUE(loaded) << loaded.error().describe();
    return std::move(*loaded);
  }

  static inline std::filesystem::path dir_;
  static inline int first_trained_ = 0;
  static inline int first_behaviors_ = 0;
};

TEST_F(GplvmQueryTest, ImportTrainsEachBehaviourOnce) {
  EXPECT_GT(first_behaviors_, 10);
  EXPECT_EQ(first_trained_, first_behaviors_);
  const LoadedIndex index = load(dir_ / "index.db");
  EXPECT_EQ(index.set->missing_gplvm(), 0);

  // Nothing changed: nothing to train.
  ImportSettings again;
  again.inputs = {dir_ / "clips"};
  again.db = dir_ / "index.db";
  again.gplvm = true;
  const auto unchanged = run_import(again, nullptr);
  ASSERT_TRUE(unchanged) << unchanged.error().describe();
  EXPECT_EQ(unchanged->gplvm_trained, 0);

  // A changed clip: only its behaviours are retrained.
  int of_clip = 0;
  for (const auto& b : index.behaviors) of_clip += b.clip.ends_with("02_03.amc") ? 1 : 0;
  ASSERT_GT(of_clip, 0);
  {
    std::FILE* f = std::fopen((dir_ / "clips" / "02_03.amc").c_str(), "a");
    ASSERT_NE(f, nullptr);
    std::fputs("\n", f);
    std::fclose(f);
  }
  const auto changed = run_import(again, nullptr);
  ASSERT_TRUE(changed) << changed.error().describe();
  EXPECT_EQ(changed->imported, 1);
  EXPECT_EQ(changed->gplvm_trained, of_clip);

  // Other settings: every model is retrained (and, through the CLI, with progress).
  const std::string db = (dir_ / "index.db").string();
  const CliRun dims5 = run("import --db " + db + " " + (dir_ / "clips").string() + " --gplvm --gplvm-dims 5");
  ASSERT_EQ(dims5.status, 0) << dims5.err;
  EXPECT_NE(dims5.err.find(std::to_string(first_behaviors_) + " GP-LVM models trained"), std::string::npos)
      << dims5.err;
  EXPECT_NE(dims5.err.find("[GP-LVM "), std::string::npos) << dims5.err;
  auto opened = Index::open(dir_ / "index.db", false);
  ASSERT_TRUE(opened);
  auto models = opened->gplvm_models("");
  ASSERT_TRUE(models);
  ASSERT_EQ(static_cast<int>(models->size()), first_behaviors_);
  for (const auto& [id, params] : *models) EXPECT_EQ(params.latent_dims(), 5) << id;
  const CliRun back = run("import --db " + db + " " + (dir_ / "clips").string() + " --gplvm -q");
  ASSERT_EQ(back.status, 0) << back.err;
}

TEST_F(GplvmQueryTest, EveryBehaviourQueriedByExampleRanksItselfFirst) {
  const LoadedIndex index = load(dir_ / "index.db");
  int checked = 0;
  for (std::size_t i = 0; i < index.behaviors.size(); i += 2) {
    const auto& b = index.behaviors[i];
    const auto features = example_features(index, b.clip, std::pair{b.start_frame, b.end_frame});
    ASSERT_TRUE(features) << features.error().describe();
    for (const char* method : {"sm-gplvm", "dspm-gplvm"}) {
      for (const bool jvh : {false, true}) {
        QuerySettings settings;
        settings.method = method;
        settings.jvh = jvh;
        settings.top = 3;
        settings.limbs = LimbChoice::all();  // the unweighted metric ranks its own behaviour first
        const auto hits = run_query(index, *features, settings);
        ASSERT_TRUE(hits) << hits.error().describe();
        ASSERT_FALSE(hits->empty());
        // First, or a twin's second: 14_06 and 14_14 are one routine performed twice,
        // and their opening jumping jacks lie within 1% of each other under the
        // sampled metric (104.4 against 105.2).
        const auto self = std::find_if(hits->begin(), hits->end(),
                                       [&](const QueryHit& h) { return h.behavior.id == b.id; });
        ASSERT_NE(self, hits->end()) << method << (jvh ? "+jvh" : "") << " " << b.clip << " " << b.start_frame;
        if (self != hits->begin()) {
          EXPECT_LE(self->match.distance, 1.02 * hits->front().match.distance)
              << method << (jvh ? "+jvh" : "") << " " << b.clip << " " << b.start_frame << " ranks "
              << self->rank << " behind " << hits->front().behavior.clip;
        }
      }
    }
    ++checked;
  }
  EXPECT_GE(checked, 5);
}

TEST_F(GplvmQueryTest, IndexWithoutModelsSaysReimportWithGplvm) {
  // A version 1 index: no behavior_gplvm table, user_version 1.
  const auto old_db = dir_ / "old.db";
  std::filesystem::copy_file(dir_ / "index.db", old_db);
  {
    auto db = sql::Database::open(old_db, sql::Database::Mode::read_write);
    ASSERT_TRUE(db);
    ASSERT_TRUE(db->exec("DROP TABLE behavior_gplvm"));
    ASSERT_TRUE(db->exec("PRAGMA user_version = 1"));
    ASSERT_TRUE(db->close());
  }
  // Readers refuse an older version (it has no checksums), naming the import that
  // migrates it; an import without --gplvm migrates it to the current version.
  const CliRun refused = run("behaviors --db " + old_db.string());
  EXPECT_EQ(refused.status, 5) << refused.err;
  EXPECT_NE(refused.err.find("older puppetsearch"), std::string::npos) << refused.err;
  {
    ImportSettings migrate;
    migrate.inputs = {dir_ / "clips"};
    migrate.db = old_db;
    const auto report = run_import(migrate, nullptr);
    ASSERT_TRUE(report) << report.error().describe();
    EXPECT_EQ(report->imported, 0);
  }
  const LoadedIndex index = load(old_db);  // readable, without models
  EXPECT_EQ(index.set->missing_gplvm(), index.set->size());
  const auto& b = index.behaviors.front();
  const auto features = example_features(index, b.clip, std::pair{b.start_frame, b.end_frame});
  ASSERT_TRUE(features);
  QuerySettings pca;
  const auto found = run_query(index, *features, pca);
  ASSERT_TRUE(found) << found.error().describe();
  EXPECT_EQ(found->front().behavior.id, b.id);
  for (const char* method : {"sm-gplvm", "dspm-gplvm"}) {
    QuerySettings settings;
    settings.method = method;
    const auto hits = run_query(index, *features, settings);
    ASSERT_FALSE(hits);
    EXPECT_EQ(hits.error().kind, ErrorKind::unsupported);
    EXPECT_NE(hits.error().message.find("re-import with --gplvm"), std::string::npos) << hits.error().message;
    const CliRun cli = run("query --db " + old_db.string() + " --example " + b.clip + " --method " + method);
    EXPECT_EQ(cli.status, 5);
    EXPECT_NE(cli.err.find("re-import with --gplvm"), std::string::npos) << cli.err;
  }
  // --gplvm then fills in the models.
  ImportSettings settings;
  settings.inputs = {dir_ / "clips"};
  settings.db = old_db;
  settings.gplvm = true;
  const auto report = run_import(settings, nullptr);
  ASSERT_TRUE(report) << report.error().describe();
  EXPECT_EQ(report->imported, 0);
  EXPECT_EQ(report->gplvm_trained, index.set->size());
  auto db = sql::Database::open(old_db, sql::Database::Mode::read_only);
  ASSERT_TRUE(db);
  auto version = db->prepare("PRAGMA user_version");
  ASSERT_TRUE(version);
  ASSERT_TRUE(version->step());
  EXPECT_EQ(version->column_int(0), kIndexSchemaVersion);
  version = sql::Statement{};
  ASSERT_TRUE(db->close());
  EXPECT_EQ(load(old_db).set->missing_gplvm(), 0);
}

}  // namespace
}  // namespace ps
