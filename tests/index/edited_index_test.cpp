// An index edited by hand or damaged: every value read is checked, so each edit is
// bad input (exit 3) naming the index, the table, the row and the column; never an
// abort, never exit 70. And single bit flips in the feature data are all caught by
// the checksums.
#include <gtest/gtest.h>

#include <random>

#include "app/query.hpp"
#include "core/file.hpp"
#include "small_index.hpp"

namespace ps {
namespace {

using test::SmallIndex;

// query loads everything; behaviors (with `listing`) the tables and the behaviour rows.
void expect_bad_input(const std::filesystem::path& db, const std::string& words, bool listing = false) {
  std::vector<std::string> commands = {"query --db " + db.string() + " --example " + test::example_clip()};
  if (listing) commands.push_back("behaviors --db " + db.string());
  for (const std::string& command : commands) {
    const CliRun result = run(command);
    EXPECT_EQ(result.status, 3) << command << "\n" << result.err;
    EXPECT_NE(result.err.find(db.string()), std::string::npos) << result.err;
    EXPECT_NE(result.err.find(words), std::string::npos) << command << "\n" << result.err;
  }
}

TEST_F(SmallIndex, EditedValuesAreBadInputNamingWhere) {
  const auto db = build();
  // Each was an abort (std::stod, bad_alloc) or exit 70 before.
  expect_bad_input(edited(db, "fps.db", "UPDATE meta SET value = 'abc' WHERE key = 'feature_fps'"),
                   "meta feature_fps is 'abc'", true);
  expect_bad_input(edited(db, "frames.db", "UPDATE behavior_features SET frames = 100000000 WHERE behavior_id = 2"),
                   "behavior_features row 2, column frames");
  expect_bad_input(edited(db, "rows.db", "UPDATE behavior_features SET frames = frames - 1 WHERE behavior_id = 1"),
                   "behavior_features row 1, column data");
  expect_bad_input(edited(db, "dropped.db", "DROP TABLE behavior_jvh"), "table behavior_jvh is missing", true);
  expect_bad_input(edited(db, "column.db", "ALTER TABLE clips DROP COLUMN subject"), "table clips has no column subject", true);
  expect_bad_input(edited(db, "text.db", "UPDATE behavior_features SET data = 'hello' WHERE behavior_id = 3"),
                   "behavior_features row 3, column data: not a blob");
  expect_bad_input(edited(db, "span.db", "UPDATE behaviors SET end_frame = start_frame WHERE id = 2"),
                   "behaviors row 2, column end_frame", true);
  expect_bad_input(edited(db, "clipfps.db", "UPDATE clips SET fps = 0"), "column fps", true);
  expect_bad_input(edited(db, "pca.db", "UPDATE behavior_pca SET components = 50 WHERE behavior_id = 1"),
                   "behavior_pca row 1, column components");
  expect_bad_input(edited(db, "lost.db", "DELETE FROM behavior_pca WHERE behavior_id = 2"),
                   "behaviour 2 has no row in behavior_pca");
  // An edited blob with its checksum left as it was.
  expect_bad_input(edited(db, "blob.db", "UPDATE behavior_jvh SET histogram = zeroblob(168) WHERE behavior_id = 1"),
                   "behavior_jvh row 1, column checksum");
}

TEST_F(SmallIndex, EditedGplvmModelsAreBadInput) {
  const auto db = build();
  ImportSettings settings;
  settings.inputs = {test::cmu("asf-amc/02")};
  settings.db = db;
  settings.gplvm = true;
  settings.gplvm_settings.frames = 20;
  ASSERT_TRUE(run_import(settings, nullptr));
  expect_bad_input(edited(db, "points.db", "UPDATE behavior_gplvm SET points = 99999"),
                   "column frames: wrong size");
  expect_bad_input(edited(db, "kernel.db", "UPDATE behavior_gplvm SET log_likelihood = log_likelihood + 1"),
                   "behavior_gplvm row 1, column checksum");
}

// Where `window` of a blob sits in the file's bytes, if exactly once.
std::optional<std::size_t> find_unique(const std::string& file, std::string_view window) {
  const auto first = file.find(window);
  if (first == std::string::npos || file.find(window, first + 1) != std::string::npos) return std::nullopt;
  return first;
}

TEST_F(SmallIndex, EveryBitFlipInFeatureDataIsDetected) {
  const auto db = build();
  ASSERT_GE(behaviors_, 3);
  // The stored feature blobs, to find their bytes in the file.
  std::vector<std::string> blobs;
  {
    auto handle = sql::Database::open(db, sql::Database::Mode::read_only);
    ASSERT_TRUE(handle);
    auto query = handle->prepare("SELECT data FROM behavior_features ORDER BY behavior_id");
    ASSERT_TRUE(query);
    while (*query->step()) {
      const auto blob = query->column_blob(0);
      blobs.emplace_back(reinterpret_cast<const char*>(blob.data()), blob.size());
    }
  }
  ASSERT_EQ(static_cast<int>(blobs.size()), behaviors_);
  const auto original = read_file(db);
  ASSERT_TRUE(original);
  std::mt19937 rng(20);
  int flips = 0;
  int detected = 0;
  for (int attempt = 0; flips < 40 && attempt < 400; ++attempt) {
    const std::size_t b = static_cast<std::size_t>(attempt) % blobs.size();
    const std::size_t offset = std::uniform_int_distribution<std::size_t>(0, blobs[b].size() - 1)(rng);
    const std::size_t start = std::min(offset, blobs[b].size() - 24);
    // Not found where the window crosses a page boundary: try another spot.
    const auto at = find_unique(*original, std::string_view(blobs[b]).substr(start, 24));
    if (!at) continue;
    std::string bytes = *original;
    bytes[*at + (offset - start)] ^= static_cast<char>(1 << (flips % 8));
    const auto flipped = dir_ / "flipped.db";
    ASSERT_TRUE(write_file_atomic(flipped, bytes));
    ++flips;
    auto index = Index::open(flipped, false);
    ASSERT_TRUE(index) << index.error().describe();
    const auto data = index->behavior_data(static_cast<std::int64_t>(b) + 1);
    if (!data && data.error().kind == ErrorKind::bad_input &&
        data.error().message.find("behavior_features row " + std::to_string(b + 1) + ", column checksum") !=
            std::string::npos) {
      ++detected;
    } else {
      ADD_FAILURE() << "flip " << flips << " in behaviour " << b + 1 << " at byte " << offset << ": "
                    << (data ? "read as if whole" : data.error().describe());
    }
    // The other behaviours still read.
    const std::size_t other = (b + 1) % blobs.size();
    EXPECT_TRUE(index->behavior_data(static_cast<std::int64_t>(other) + 1));
    std::filesystem::remove(flipped);
  }
  EXPECT_EQ(flips, 40);
  EXPECT_EQ(detected, flips);
}

TEST_F(SmallIndex, OlderIndexesAreRefusedToReadersAndMigratedByImport) {
  const auto db = build();
  const auto old = edited(db, "old.db",
                          "CREATE TABLE j2 AS SELECT behavior_id, histogram FROM behavior_jvh; "
                          "DROP TABLE behavior_jvh; ALTER TABLE j2 RENAME TO behavior_jvh; "
                          "CREATE TABLE f2 AS SELECT behavior_id, frames, dims, data FROM behavior_features; "
                          "DROP TABLE behavior_features; ALTER TABLE f2 RENAME TO behavior_features; "
                          "PRAGMA user_version = 2");
  const CliRun read = run("behaviors --db " + old.string());
  EXPECT_EQ(read.status, 5) << read.err;
  EXPECT_NE(read.err.find("older puppetsearch"), std::string::npos) << read.err;
  EXPECT_NE(read.err.find("import --db " + old.string()), std::string::npos) << read.err;
  const CliRun migrate = run("import -q --db " + old.string() + " " + test::cmu("asf-amc/02").string());
  ASSERT_EQ(migrate.status, 0) << migrate.err;
  EXPECT_NE(migrate.err.find("3 unchanged"), std::string::npos) << migrate.err;
  auto index = Index::open(old, false);
  ASSERT_TRUE(index) << index.error().describe();
  const auto settings = RetrievalSettings{};
  const auto loaded = load_index(*index, settings);
  ASSERT_TRUE(loaded) << loaded.error().describe();
  EXPECT_EQ(static_cast<int>(loaded->behaviors.size()), behaviors_);
}

}  // namespace
}  // namespace ps
