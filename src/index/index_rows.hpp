// Decoding of the index's rows once their columns are read: every value checked
// (types, ranges, blob sizes against the declared shapes before anything is
// allocated, checksums) so that an edited, damaged or foreign index is bad input
// naming the file, the table, the row and the column, never a crash. The reader
// (index.cpp) and the fuzz target fuzz_index_rows use these same functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "index/index.hpp"

namespace ps {

// Where a value came from, for messages: "FILE: TABLE row ID, column COLUMN: ...".
struct RowRef {
  std::string_view file;
  std::string_view table;
  std::int64_t id = 0;
};
Error corrupt_row(const RowRef& row, std::string_view column, std::string_view problem);

// Typed reads of a result row; the first value of the wrong type or out of range is
// kept in `error` (later reads then return zeros), so a row is read, then checked once.
class RowReader {
 public:
  RowReader(const sql::Statement& statement, RowRef row) : s_(statement), row_(row) {}
  std::int64_t integer(int column, std::string_view name, std::int64_t low = INT64_MIN,
                       std::int64_t high = INT64_MAX);
  double real(int column, std::string_view name);  // finite; integer or real
  std::span<const std::byte> blob(int column, std::string_view name);
  std::string text(int column) const { return s_.column_text(column); }
  void fail(std::string_view column, std::string_view problem) {
    if (!error) error = corrupt_row(row_, column, problem);
  }
  std::optional<Error> error;

 private:
  const sql::Statement& s_;
  RowRef row_;
};

// The 64-bit FNV-1a of a row's shape and blobs (each blob prefixed by its size), as
// stored in the row's `checksum` column (two's complement, SQLite integers are signed).
// FNV-1a's steps are bijections, so any change of a single byte changes it.
std::int64_t row_checksum(std::span<const std::int64_t> shape, std::span<const std::span<const std::byte>> blobs);

// Writes a new meta.content_token inside the caller's transaction (every change of
// the index's content does): random, so that no two contents of any index share one
// (a counter would repeat after `import --rebuild`). index.hpp's content_token.
Status renew_content_token(const sql::Database& db);
// One transaction that changes what a query file holds: the token is renewed in it.
template <typename Body>
Status changing_transaction(const sql::Database& db, Body&& body) {
  return sql::transaction(db, [&]() -> Status {
    if (auto renewed = renew_content_token(db); !renewed) return renewed;
    return body();
  });
}

// meta.feature_fps: a decimal number of frames per second in (0, 1000].
Expected<double> parse_feature_fps(std::string_view text, std::string_view file);

// One behaviour's columns as read (behavior_features, behavior_pca, behavior_jvh).
struct BehaviorRow {
  std::int64_t id = 0;
  std::int64_t start_frame = 0, end_frame = 0;
  std::int64_t frames = 0, dims = 0;
  std::span<const std::byte> features;
  std::int64_t features_checksum = 0;
  std::int64_t pca_dims = 0, components = 0;
  std::span<const std::byte> mean, basis, variances;
  std::int64_t pca_checksum = 0;
  std::span<const std::byte> histogram;
  std::int64_t jvh_checksum = 0;
};
std::int64_t features_checksum(std::int64_t frames, std::int64_t dims, std::span<const std::byte> data);
std::int64_t pca_checksum(std::int64_t dims, std::int64_t components, std::span<const std::byte> mean,
                          std::span<const std::byte> basis, std::span<const std::byte> variances);
std::int64_t jvh_checksum(std::span<const std::byte> histogram);
Expected<BehaviorData> decode_behavior(const BehaviorRow& row, std::string_view file);

// One behavior_gplvm row as read.
struct GplvmRow {
  std::int64_t id = 0;
  std::string_view settings;
  std::int64_t points = 0, latent_dims = 0;
  std::span<const std::byte> frames, latent, kernel;
  double log_likelihood = 0;
  std::int64_t checksum = 0;
};
std::int64_t gplvm_checksum(std::string_view settings, std::int64_t points, std::int64_t latent_dims,
                            std::span<const std::byte> frames, std::span<const std::byte> latent,
                            std::span<const std::byte> kernel, double log_likelihood);
Expected<GplvmParams> decode_gplvm(const GplvmRow& row, std::string_view file);

}  // namespace ps
