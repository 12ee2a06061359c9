// The precomputed query file beside an index (`INDEX.query`): every array of the
// index's ModelSet (app/query.hpp's load_index builds it from the index's rows), laid
// out so that opening it maps the file and views the arrays in place. Opening costs
// milliseconds whatever the index's size, and a query reads only the pages it touches;
// without it, every load reads every behaviour's rows from SQLite and rebuilds the
// set. docs/index.md describes the format.
//
// The file says what it was built from (the index's content token, a fingerprint of
// the behaviour table in the set's order, the frame rate and the retrieval settings
// that shape the set); open refuses one built from anything else, one cut short, or
// one whose header or offsets fail their checksums, saying why. The caller then
// builds from the index as before (and may write the file anew).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>

#include "core/error.hpp"
#include "index/index.hpp"
#include "retrieval/candidates.hpp"
#include "retrieval/model.hpp"
#include "retrieval/settings.hpp"

namespace ps {

constexpr std::uint32_t kQueryFileVersion = 1;

// INDEX.query beside INDEX.
std::filesystem::path query_file_path(const std::filesystem::path& index);

// What a query file must have been built from to be used.
struct QueryFileKey {
  std::string token;             // the index's meta.content_token (at most 32 characters)
  std::uint64_t behaviors = 0;   // behaviors_fingerprint of the set's behaviours
  double feature_fps = 30;
  int subspace_dims = 5;         // RetrievalSettings::subspace_dims, samples and seed
  int samples = 50;
  std::uint64_t seed = 0;
};
QueryFileKey query_file_key(std::string token, std::uint64_t behaviors, double feature_fps,
                            const RetrievalSettings& settings);

// FNV-1a of each behaviour's id, clip, skeleton and frame span, in the given order.
std::uint64_t behaviors_fingerprint(std::span<const BehaviorEntry> behaviors);

// Writes `set` (without GP-LVM models) to a temporary file beside `path`, then renames
// it over `path`: the file is whole or absent.
Status write_query_file(const std::filesystem::path& path, const QueryFileKey& key, const ModelSet& set);

// The set viewing the mapped file (which stays mapped while any copy of the set lives),
// or why the file cannot be used: ErrorKind::io when it is absent or unreadable,
// bad_input when it is cut short, damaged, stale or from another version.
Expected<ModelSet> open_query_file(const std::filesystem::path& path, const QueryFileKey& key);

// INDEX.candidates beside INDEX (and INDEX.candidates.graph): the candidate stage's
// index (retrieval/candidates.hpp) of the set, for sets large enough to need one.
std::filesystem::path candidate_file_path(const std::filesystem::path& index);

// The candidate index for `set` (the index's, in the order load_index keeps): opened
// from INDEX.candidates when it was built for `key` (the query file's; none: never
// kept), else built, saying so on stderr, and written there when the index's folder
// can be written. A stale or damaged file is said so and rebuilt.
Expected<std::shared_ptr<const CandidateIndex>> load_candidates(const std::filesystem::path& index,
                                                                const ModelSet& set,
                                                                const std::optional<QueryFileKey>& key);

}  // namespace ps
