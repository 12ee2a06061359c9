// The index's GP-LVM models (table behavior_gplvm, schema version 2; checksums since
// 3): stored, listed by what still needs training, and loaded (checked in index_rows).
#include <cstring>

#include "index/index.hpp"
#include "index/index_rows.hpp"

namespace ps {

namespace {

template <typename T>
std::span<const std::byte> bytes_of(const T* data, std::size_t count) {
  return {reinterpret_cast<const std::byte*>(data), count * sizeof(T)};
}

Expected<bool> has_gplvm_table(const sql::Database& db) {
  auto query = db.prepare("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'behavior_gplvm'");
  if (!query) return query.take_error();
  auto row = query->step();
  if (!row) return row.take_error();
  return *row;
}

}  // namespace

std::string gplvm_settings_key(const GplvmSettings& settings) {
  return fmt::format("q={} frames={} iterations={} min_noise={} motion_floor={}", settings.latent_dims,
                     settings.frames, settings.iterations, settings.min_noise_variance,
                     settings.motion_floor);
}

Expected<std::unordered_map<std::int64_t, GplvmParams>> Index::gplvm_models(
    const std::string& settings_key) const {
  std::unordered_map<std::int64_t, GplvmParams> out;
  auto exists = has_gplvm_table(db_);
  if (!exists) return exists.take_error();
  if (!*exists) return out;
  auto query = db_.prepare(
      "SELECT behavior_id, settings, points, latent_dims, frames, latent, kernel, log_likelihood, "
      "checksum FROM behavior_gplvm WHERE ?1 = '' OR settings = ?1");
  if (!query) return query.take_error();
  query->bind(1, settings_key);
  const std::string file = path().string();
  for (;;) {
    auto row = query->step();
    if (!row) return row.take_error();
    if (!*row) break;
    const std::int64_t id = query->column_int(0);
    RowReader r(*query, RowRef{file, "behavior_gplvm", id});
    GplvmRow raw;
    raw.id = id;
    const std::string settings = r.text(1);
    raw.settings = settings;
    raw.points = r.integer(2, "points");
    raw.latent_dims = r.integer(3, "latent_dims");
    raw.frames = r.blob(4, "frames");
    raw.latent = r.blob(5, "latent");
    raw.kernel = r.blob(6, "kernel");
    raw.log_likelihood = r.real(7, "log_likelihood");
    raw.checksum = r.integer(8, "checksum");
    if (r.error) return *r.error;
    auto params = decode_gplvm(raw, file);
    if (!params) return params.take_error();
    out.emplace(id, std::move(*params));
  }
  return out;
}

Expected<std::vector<std::int64_t>> Index::behaviors_without_gplvm(const std::string& settings_key) const {
  auto exists = has_gplvm_table(db_);
  if (!exists) return exists.take_error();
  auto query = db_.prepare(
      *exists ? "SELECT b.id FROM behaviors b LEFT JOIN behavior_gplvm g ON g.behavior_id = b.id "
                "WHERE g.behavior_id IS NULL OR g.settings != ? ORDER BY b.id"
              : "SELECT id FROM behaviors WHERE ? IS NOT NULL ORDER BY id");
  if (!query) return query.take_error();
  query->bind(1, settings_key);
  std::vector<std::int64_t> out;
  for (;;) {
    auto row = query->step();
    if (!row) return row.take_error();
    if (!*row) break;
    out.push_back(query->column_int(0));
  }
  return out;
}

Status Index::put_gplvm(const std::vector<std::pair<std::int64_t, GplvmParams>>& models,
                        const std::string& settings_key) {
  return changing_transaction(db_, [&]() -> Status {
    auto insert = db_.prepare(
        "INSERT OR REPLACE INTO behavior_gplvm(behavior_id, settings, points, latent_dims, frames, "
        "latent, kernel, log_likelihood, checksum) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)");
    if (!insert) return insert.take_error();
    for (const auto& [id, params] : models) {
      const std::vector<std::int32_t> frames(params.frames.begin(), params.frames.end());
      const double kernel[4] = {params.rbf_variance, params.inverse_width, params.bias_variance,
                                params.noise_variance};
      const auto frame_bytes = bytes_of(frames.data(), frames.size());
      const auto latent = bytes_of(params.latent.data(), static_cast<std::size_t>(params.latent.size()));
      const auto kernel_bytes = bytes_of(kernel, 4);
      const auto points = static_cast<std::int64_t>(frames.size());
      insert->bind(1, id).bind(2, settings_key).bind(3, points)
          .bind(4, std::int64_t{params.latent_dims()})
          .bind_blob(5, frame_bytes).bind_blob(6, latent).bind_blob(7, kernel_bytes)
          .bind(8, params.log_likelihood)
          .bind(9, gplvm_checksum(settings_key, points, params.latent_dims(), frame_bytes, latent,
                                  kernel_bytes, params.log_likelihood));
      if (auto done = insert->run(); !done) return done;
    }
    return ok();
  });
}

}  // namespace ps
