// The precomputed query file (app/query_file.hpp) on real CMU clips: a set mapped from
// it ranks exactly as one built from the index's rows, and a damaged, cut short or
// stale file is never used (the load falls back to the rows, ranks as they do, and
// writes the file anew).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>

#include "app/import.hpp"
#include "app/query.hpp"
#include "app/query_file.hpp"
#include "support/scratch_dir.hpp"
#include "support/data.hpp"

namespace ps {
namespace {

class QueryFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ImportSettings settings;
    // Two skeleton groups' worth of subjects, jumping jacks among them.
    settings.inputs = {test::cmu("asf-amc/14/14_06.amc"), test::cmu("asf-amc/14/14_14.amc"),
                       test::cmu("asf-amc/02/02_01.amc"), test::cmu("asf-amc/13/13_11.amc")};
    settings.db = db();
    const auto report = run_import(settings, nullptr);
    ASSERT_TRUE(report) << report.error().describe();
  }

  std::filesystem::path db() const { return dir_ / "index.db"; }
  std::filesystem::path file() const { return query_file_path(db()); }

  LoadedIndex load(const RetrievalSettings& settings = {}) {
    auto index = Index::open(db(), false);
    EXPECT_TRUE(index) << index.error().describe();
    auto loaded = load_index(*index, settings);
    EXPECT_TRUE(loaded) << loaded.error().describe();
    return std::move(*loaded);
  }

  // The file's bytes, and written back.
  std::string bytes() const {
    std::ifstream in(file(), std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
  }
  void write(const std::string& contents) const {
    std::ofstream out(file(), std::ios::binary | std::ios::trunc);
    out << contents;
  }

  test::ScratchDir scratch_{"query_file"};
  const std::filesystem::path dir_ = scratch_.path();
};

// Every ranking the tests compare: the take with each PCA-based metric and DTW, and two
// example windows, ids and scores in order.
std::vector<std::pair<std::int64_t, double>> rankings(const LoadedIndex& index, const RetrievalSettings& retrieval = {}) {
  std::vector<std::pair<std::int64_t, double>> out;
  const auto add = [&](const Expected<std::vector<QueryHit>>& hits) {
    ASSERT_TRUE(hits) << hits.error().describe();
    for (const QueryHit& hit : *hits) out.emplace_back(hit.behavior.id, hit.match.score);
    out.emplace_back(-1, 0);  // between rankings
  };
  for (const char* method : {"dtw", "sm-pca", "msm", "dspm-pca"}) {
    QuerySettings settings;
    settings.method = method;
    settings.top = 20;
    settings.retrieval = retrieval;
    add(run_take_query(index, test::source_dir() / "examples/jumping-jacks.take.csv", settings));
    for (const auto& [clip, range] : {std::pair{"asf-amc/14/14_14.amc", std::pair{30, 200}},
                                      std::pair{"asf-amc/02/02_01.amc", std::pair{0, 120}}}) {
      auto features = example_features(index, test::cmu(clip), range);
      EXPECT_TRUE(features) << features.error().describe();
      if (features) add(run_query(index, *features, settings));
    }
  }
  return out;
}

template <class T>
std::vector<T> copy(std::span<const T> s) {
  return {s.begin(), s.end()};
}

TEST_F(QueryFileTest, AMappedSetRanksExactlyAsTheIndexRows) {
  ASSERT_FALSE(std::filesystem::exists(file()));  // run_import alone leaves none
  const LoadedIndex fresh = load();
  EXPECT_FALSE(fresh.from_query_file);
  ASSERT_TRUE(std::filesystem::exists(file()));  // written by that load
  const LoadedIndex mapped = load();
  ASSERT_TRUE(mapped.from_query_file);
  ASSERT_EQ(mapped.set->size(), fresh.set->size());
  const ModelSetArrays a = fresh.set->arrays(), b = mapped.set->arrays();
  EXPECT_EQ(copy(a.bases), copy(b.bases));
  EXPECT_EQ(copy(a.lane_bases), copy(b.lane_bases));
  EXPECT_EQ(copy(a.lane_probes), copy(b.lane_probes));
  EXPECT_EQ(copy(a.sampled), copy(b.sampled));
  EXPECT_EQ(copy(a.features), copy(b.features));
  EXPECT_EQ(copy(a.feature_offsets), copy(b.feature_offsets));
  EXPECT_EQ(copy(a.histograms), copy(b.histograms));
  const auto expected = rankings(fresh);
  EXPECT_GT(expected.size(), 100u);
  EXPECT_EQ(rankings(mapped), expected);
  // The behaviours and groups come from the index either way.
  ASSERT_EQ(mapped.behaviors.size(), fresh.behaviors.size());
  for (std::size_t i = 0; i < fresh.behaviors.size(); ++i) EXPECT_EQ(mapped.behaviors[i].id, fresh.behaviors[i].id);
  EXPECT_EQ(mapped.groups.size(), fresh.groups.size());
  EXPECT_GE(fresh.groups.size(), 2u);
}

TEST_F(QueryFileTest, ADamagedOrCutShortFileIsNotUsedAndIsWrittenAnew) {
  const LoadedIndex fresh = load();
  const auto expected = rankings(fresh);
  const std::string good = bytes();
  // The feature offsets section, found by its contents.
  const auto offsets = fresh.set->arrays().feature_offsets;
  const std::string needle(reinterpret_cast<const char*>(offsets.data()) + 8, (offsets.size() - 1) * 8);
  const auto at = good.find(needle);
  ASSERT_NE(at, std::string::npos);
  struct Damage {
    const char* what;
    std::string contents;
  };
  std::vector<Damage> damages;
  damages.push_back({"cut short by a byte", good.substr(0, good.size() - 1)});
  damages.push_back({"cut to half", good.substr(0, good.size() / 2)});
  damages.push_back({"one byte more", good + '\0'});
  damages.push_back({"empty", ""});
  std::string header = good;
  header[60] = static_cast<char>(header[60] ^ 0x10);  // inside the header
  damages.push_back({"a header bit flipped", header});
  std::string section = good;
  section[at + 8 * (offsets.size() / 2)] ^= 0x01;  // one behaviour's offset
  damages.push_back({"an offset bit flipped", section});
  std::string magic = good;
  magic[0] = 'X';
  damages.push_back({"another magic", magic});
  for (const Damage& damage : damages) {
    SCOPED_TRACE(damage.what);
    write(damage.contents);
    const LoadedIndex loaded = load();
    EXPECT_FALSE(loaded.from_query_file);
    // Built from the rows: the same arrays (ranked once, the first time).
    EXPECT_EQ(copy(loaded.set->arrays().features), copy(fresh.set->arrays().features));
    EXPECT_EQ(copy(loaded.set->arrays().lane_bases), copy(fresh.set->arrays().lane_bases));
    if (&damage == &damages.front()) {
      EXPECT_EQ(rankings(loaded), expected);
    }
    EXPECT_EQ(bytes(), good);  // rewritten whole
    EXPECT_TRUE(load().from_query_file);
  }
}

TEST_F(QueryFileTest, AStaleFileIsNotUsed) {
  const LoadedIndex before = load();
  ASSERT_TRUE(load().from_query_file);
  // Other settings that shape the set: not this file.
  RetrievalSettings four;
  four.subspace_dims = 4;
  const LoadedIndex dims = load(four);
  EXPECT_FALSE(dims.from_query_file);
  EXPECT_EQ(dims.set->subspace_dims(), 4);
  EXPECT_TRUE(load(four).from_query_file);  // rewritten for them
  EXPECT_FALSE(load().from_query_file);     // so the defaults' is stale now
  // A clip removed: the index's content token changes, and the file with it.
  const std::string before_token = [&] {
    auto index = Index::open(db(), false);
    return index->content_token()->value();
  }();
  {
    auto index = Index::open(db(), true);
    ASSERT_TRUE(index);
    ASSERT_TRUE(index->remove_clip(before.behaviors.back().clip));
    EXPECT_NE(index->content_token()->value(), before_token);
  }
  ASSERT_TRUE(load().from_query_file == false);
  const LoadedIndex mapped = load();
  ASSERT_TRUE(mapped.from_query_file);
  EXPECT_LT(mapped.set->size(), before.set->size());
  std::filesystem::remove(file());
  const LoadedIndex fresh = load();
  EXPECT_FALSE(fresh.from_query_file);
  EXPECT_EQ(rankings(mapped), rankings(fresh));
}

TEST_F(QueryFileTest, WithoutAContentTokenNoFileIsWritten) {
  // An index no import of this version wrote: nothing to tell its contents by.
  {
    auto index = Index::open(db(), true);
    ASSERT_TRUE(index);
    ASSERT_TRUE(index->database().exec("DELETE FROM meta WHERE key = 'content_token'"));
  }
  EXPECT_FALSE(load().from_query_file);
  EXPECT_FALSE(std::filesystem::exists(file()));
  {
    auto index = Index::open(db(), true);
    ASSERT_TRUE(index->ensure_content_token());
  }
  EXPECT_FALSE(load().from_query_file);
  EXPECT_TRUE(load().from_query_file);
}

}  // namespace
}  // namespace ps
