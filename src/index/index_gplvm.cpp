// The index's GP-LVM models (table behavior_gplvm, schema version 2): stored,
// listed by what still needs training, and loaded.
#include <cstring>

#include "index/index.hpp"

namespace ps {

namespace {

template <typename T>
std::span<const std::byte> bytes_of(const T* data, std::size_t count) {
  return {reinterpret_cast<const std::byte*>(data), count * sizeof(T)};
}

template <typename T>
bool copy_blob(std::span<const std::byte> blob, T* out, std::size_t count) {
  if (blob.size() != count * sizeof(T)) return false;
  if (count > 0) std::memcpy(out, blob.data(), blob.size());
  return true;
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
      "SELECT behavior_id, points, latent_dims, frames, latent, kernel, log_likelihood "
      "FROM behavior_gplvm WHERE ?1 = '' OR settings = ?1");
  if (!query) return query.take_error();
  query->bind(1, settings_key);
  for (;;) {
    auto row = query->step();
    if (!row) return row.take_error();
    if (!*row) break;
    const std::int64_t id = query->column_int(0);
    const auto points = query->column_int(1);
    const auto q = query->column_int(2);
    auto corrupt = [&](std::string_view why) {
      return file_error(ErrorKind::bad_input, path().string(), "GP-LVM model of behaviour {} {}", id, why);
    };
    if (points < 2 || points > 100000 || q < 1 || q > 10) return corrupt("has corrupt shapes");
    GplvmParams params;
    std::vector<std::int32_t> frames(static_cast<std::size_t>(points));
    params.latent.resize(points, q);
    double kernel[4];
    if (!copy_blob(query->column_blob(3), frames.data(), frames.size()) ||
        !copy_blob(query->column_blob(4), params.latent.data(), static_cast<std::size_t>(params.latent.size())) ||
        !copy_blob(query->column_blob(5), kernel, 4)) {
      return corrupt("has blobs of the wrong size");
    }
    params.frames.assign(frames.begin(), frames.end());
    params.rbf_variance = kernel[0];
    params.inverse_width = kernel[1];
    params.bias_variance = kernel[2];
    params.noise_variance = kernel[3];
    params.log_likelihood = query->column_double(6);
    out.emplace(id, std::move(params));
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
  return sql::transaction(db_, [&]() -> Status {
    auto insert = db_.prepare(
        "INSERT OR REPLACE INTO behavior_gplvm(behavior_id, settings, points, latent_dims, frames, "
        "latent, kernel, log_likelihood) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
    if (!insert) return insert.take_error();
    for (const auto& [id, params] : models) {
      const std::vector<std::int32_t> frames(params.frames.begin(), params.frames.end());
      const double kernel[4] = {params.rbf_variance, params.inverse_width, params.bias_variance,
                                params.noise_variance};
      insert->bind(1, id).bind(2, settings_key).bind(3, static_cast<std::int64_t>(frames.size()))
          .bind(4, std::int64_t{params.latent_dims()})
          .bind_blob(5, bytes_of(frames.data(), frames.size()))
          .bind_blob(6, bytes_of(params.latent.data(), static_cast<std::size_t>(params.latent.size())))
          .bind_blob(7, bytes_of(kernel, 4))
          .bind(8, params.log_likelihood);
      if (auto done = insert->run(); !done) return done;
    }
    return ok();
  });
}

}  // namespace ps
