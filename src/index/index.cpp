#include "index/index.hpp"

#include <chrono>
#include <climits>
#include <random>

#include <unistd.h>

#include "core/hash.hpp"
#include "index/index_rows.hpp"

namespace ps {

namespace {

std::span<const std::byte> bytes_of(const float* data, Eigen::Index count) {
  return {reinterpret_cast<const std::byte*>(data), static_cast<std::size_t>(count) * sizeof(float)};
}

// Frames per second as stored for a clip: positive and finite.
double clip_fps(RowReader& reader, int column) {
  const double fps = reader.real(column, "fps");
  if (!reader.error && (fps <= 0 || fps > 100000)) reader.fail("fps", "out of range");
  return fps;
}

}  // namespace

Status renew_content_token(const sql::Database& db) {
  std::random_device device;
  const std::uint64_t token = (std::uint64_t{device()} << 32 ^ device()) ^
                              static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()) ^
                              (static_cast<std::uint64_t>(::getpid()) << 17);
  auto set = db.prepare("INSERT OR REPLACE INTO meta(key, value) VALUES ('content_token', ?)");
  if (!set) return set.take_error();
  set->bind(1, hex64(token));
  return set->run();
}

Expected<std::optional<std::string>> Index::content_token() const {
  auto query = db_.prepare("SELECT value FROM meta WHERE key = 'content_token'");
  if (!query) return query.take_error();
  auto row = query->step();
  if (!row) return row.take_error();
  if (!*row) return std::optional<std::string>{};
  return std::optional<std::string>{query->column_text(0)};
}

Status Index::ensure_content_token() {
  auto token = content_token();
  if (!token) return token.take_error();
  if (*token) return ok();
  return sql::transaction(db_, [&]() -> Status { return renew_content_token(db_); });
}

Expected<std::optional<std::string>> Index::clip_hash(const std::string& path) const {
  auto query = db_.prepare("SELECT content_hash FROM clips WHERE path = ?");
  if (!query) return query.take_error();
  query->bind(1, path);
  auto row = query->step();
  if (!row) return row.take_error();
  if (!*row) return std::optional<std::string>{};
  return std::optional<std::string>{query->column_text(0)};
}

Expected<std::int64_t> Index::put_clip(const ClipRecord& record) {
  std::int64_t clip_id = 0;
  const auto status = changing_transaction(db_, [&]() -> Status {
    auto remove = db_.prepare("DELETE FROM clips WHERE path = ?");
    if (!remove) return remove.take_error();
    remove->bind(1, record.clip.path);
    if (auto done = remove->run(); !done) return done;

    const std::string skeleton_hash =
        hex64(fnv1a(record.skeleton_key.empty() ? record.skeleton_json : record.skeleton_key));
    auto skeleton = db_.prepare(
        "INSERT INTO skeletons(name, hash, definition) VALUES (?, ?, ?) "
        "ON CONFLICT(hash) DO UPDATE SET name = name RETURNING id");
    if (!skeleton) return skeleton.take_error();
    skeleton->bind(1, record.clip.skeleton).bind(2, skeleton_hash).bind(3, record.skeleton_json);
    auto skeleton_row = skeleton->step();
    if (!skeleton_row) return skeleton_row.take_error();
    const std::int64_t skeleton_id = skeleton->column_int(0);
    skeleton = sql::Statement{};

    auto clip = db_.prepare(
        "INSERT INTO clips(path, content_hash, format, fps, frames, skeleton_id, subject, "
        "description) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
    if (!clip) return clip.take_error();
    const ClipEntry& c = record.clip;
    clip->bind(1, c.path).bind(2, c.content_hash).bind(3, c.format).bind(4, c.fps)
        .bind(5, std::int64_t{c.frames}).bind(6, skeleton_id).bind(7, c.subject)
        .bind(8, c.description);
    if (auto done = clip->run(); !done) return done;
    clip_id = db_.last_insert_id();

    auto behavior = db_.prepare(
        "INSERT INTO behaviors(clip_id, start_frame, end_frame, description) VALUES (?, ?, ?, ?)");
    auto features = db_.prepare(
        "INSERT INTO behavior_features(behavior_id, frames, dims, data, checksum) VALUES (?, ?, ?, ?, ?)");
    auto pca = db_.prepare(
        "INSERT INTO behavior_pca(behavior_id, dims, components, mean, basis, variances, checksum) "
        "VALUES (?, ?, ?, ?, ?, ?, ?)");
    auto jvh = db_.prepare("INSERT INTO behavior_jvh(behavior_id, histogram, checksum) VALUES (?, ?, ?)");
    if (!behavior) return behavior.take_error();
    if (!features) return features.take_error();
    if (!pca) return pca.take_error();
    if (!jvh) return jvh.take_error();
    for (const BehaviorData& b : record.behaviors) {
      behavior->bind(1, clip_id).bind(2, std::int64_t{b.start_frame})
          .bind(3, std::int64_t{b.end_frame}).bind(4, b.description.empty() ? c.description : b.description);
      if (auto done = behavior->run(); !done) return done;
      const std::int64_t id = db_.last_insert_id();
      const auto data = bytes_of(b.features.data(), b.features.size());
      features->bind(1, id).bind(2, std::int64_t{b.features.rows()})
          .bind(3, std::int64_t{b.features.cols()})
          .bind_blob(4, data)
          .bind(5, features_checksum(b.features.rows(), b.features.cols(), data));
      if (auto done = features->run(); !done) return done;
      const auto mean = bytes_of(b.pca.mean.data(), b.pca.mean.size());
      const auto basis = bytes_of(b.pca.basis.data(), b.pca.basis.size());
      const auto variances = bytes_of(b.pca.variances.data(), b.pca.variances.size());
      pca->bind(1, id).bind(2, std::int64_t{b.pca.dims()}).bind(3, std::int64_t{b.pca.components()})
          .bind_blob(4, mean).bind_blob(5, basis).bind_blob(6, variances)
          .bind(7, pca_checksum(b.pca.dims(), b.pca.components(), mean, basis, variances));
      if (auto done = pca->run(); !done) return done;
      const auto histogram = bytes_of(b.velocity_histogram.data(), b.velocity_histogram.size());
      jvh->bind(1, id).bind_blob(2, histogram).bind(3, jvh_checksum(histogram));
      if (auto done = jvh->run(); !done) return done;
    }
    return ok();
  });
  if (!status) return Error(status.error());
  return clip_id;
}

Status Index::remove_clip(const std::string& path) {
  return changing_transaction(db_, [&]() -> Status {
    auto remove = db_.prepare("DELETE FROM clips WHERE path = ?");
    if (!remove) return remove.take_error();
    remove->bind(1, path);
    return remove->run();
  });
}

Expected<std::vector<ClipEntry>> Index::clips() const {
  const std::string file = path().string();  // RowRef points into it
  auto query = db_.prepare(
      "SELECT c.id, c.path, c.content_hash, c.format, c.fps, c.frames, s.name, c.subject, "
      "c.description FROM clips c JOIN skeletons s ON s.id = c.skeleton_id ORDER BY c.id");
  if (!query) return query.take_error();
  std::vector<ClipEntry> out;
  for (;;) {
    auto row = query->step();
    if (!row) return row.take_error();
    if (!*row) break;
    RowReader r(*query, RowRef{file, "clips", query->column_int(0)});
    ClipEntry clip{r.integer(0, "id"), r.text(1), r.text(2), r.text(3), clip_fps(r, 4),
                   static_cast<int>(r.integer(5, "frames", 0, INT_MAX)), r.text(6), r.text(7), r.text(8)};
    if (r.error) return *r.error;
    out.push_back(std::move(clip));
  }
  return out;
}

Expected<std::vector<BehaviorEntry>> Index::behaviors() const {
  const std::string file = path().string();  // RowRef points into it
  auto query = db_.prepare(
      "SELECT b.id, b.clip_id, c.path, b.start_frame, b.end_frame, c.fps, b.description, "
      "c.skeleton_id, c.description FROM behaviors b JOIN clips c ON c.id = b.clip_id ORDER BY b.id");
  if (!query) return query.take_error();
  std::vector<BehaviorEntry> out;
  for (;;) {
    auto row = query->step();
    if (!row) return row.take_error();
    if (!*row) break;
    RowReader r(*query, RowRef{file, "behaviors", query->column_int(0)});
    BehaviorEntry entry{r.integer(0, "id"), r.integer(1, "clip_id"), r.text(2),
                        static_cast<int>(r.integer(3, "start_frame", 0, INT_MAX - 1)),
                        static_cast<int>(r.integer(4, "end_frame", 1, INT_MAX)), 0.0, r.text(6),
                        r.integer(7, "skeleton_id"), r.text(8)};
    if (!r.error && entry.end_frame <= entry.start_frame) r.fail("end_frame", "not after start_frame");
    if (r.error) return *r.error;
    RowReader clip(*query, RowRef{file, "clips", entry.clip_id});
    entry.fps = clip_fps(clip, 5);
    if (clip.error) return *clip.error;
    out.push_back(std::move(entry));
  }
  return out;
}

Expected<BehaviorData> Index::behavior_data(std::int64_t behavior_id) const {
  // LEFT JOINs, so that a behaviour missing one of its rows is named, not "no such id".
  auto query = db_.prepare(
      "SELECT b.start_frame, b.end_frame, f.behavior_id, f.frames, f.dims, f.data, f.checksum, "
      "p.behavior_id, p.dims, p.components, p.mean, p.basis, p.variances, p.checksum, "
      "j.behavior_id, j.histogram, j.checksum FROM behaviors b "
      "LEFT JOIN behavior_features f ON f.behavior_id = b.id "
      "LEFT JOIN behavior_pca p ON p.behavior_id = b.id "
      "LEFT JOIN behavior_jvh j ON j.behavior_id = b.id WHERE b.id = ?");
  if (!query) return query.take_error();
  query->bind(1, behavior_id);
  auto row = query->step();
  if (!row) return row.take_error();
  if (!*row) return make_error(ErrorKind::usage, "no behaviour with id {} in the index", behavior_id);
  const std::string file = path().string();
  for (const auto& [column, table] : {std::pair{2, "behavior_features"}, {7, "behavior_pca"}, {14, "behavior_jvh"}}) {
    if (query->column_is_null(column)) {
      return file_error(ErrorKind::bad_input, file,
                        "corrupt index: behaviour {} has no row in {} (rebuild it with `import --rebuild`)",
                        behavior_id, table);
    }
  }
  BehaviorRow raw;
  raw.id = behavior_id;
  RowReader b(*query, RowRef{file, "behaviors", behavior_id});
  raw.start_frame = b.integer(0, "start_frame");
  raw.end_frame = b.integer(1, "end_frame");
  if (b.error) return *b.error;
  RowReader f(*query, RowRef{file, "behavior_features", behavior_id});
  raw.frames = f.integer(3, "frames");
  raw.dims = f.integer(4, "dims");
  raw.features = f.blob(5, "data");
  raw.features_checksum = f.integer(6, "checksum");
  if (f.error) return *f.error;
  RowReader p(*query, RowRef{file, "behavior_pca", behavior_id});
  raw.pca_dims = p.integer(8, "dims");
  raw.components = p.integer(9, "components");
  raw.mean = p.blob(10, "mean");
  raw.basis = p.blob(11, "basis");
  raw.variances = p.blob(12, "variances");
  raw.pca_checksum = p.integer(13, "checksum");
  if (p.error) return *p.error;
  RowReader j(*query, RowRef{file, "behavior_jvh", behavior_id});
  raw.histogram = j.blob(15, "histogram");
  raw.jvh_checksum = j.integer(16, "checksum");
  if (j.error) return *j.error;
  return decode_behavior(raw, file);
}

Expected<IndexStats> Index::stats() const {
  auto query = db_.prepare(
      "SELECT (SELECT COUNT(*) FROM clips), (SELECT COUNT(*) FROM behaviors), "
      "(SELECT COALESCE(SUM(frames / fps), 0) FROM clips), "
      "(SELECT COALESCE(SUM(LENGTH(data)), 0) FROM behavior_features)");
  if (!query) return query.take_error();
  auto row = query->step();
  if (!row) return row.take_error();
  IndexStats stats;
  stats.clips = static_cast<int>(query->column_int(0));
  stats.behaviors = static_cast<int>(query->column_int(1));
  stats.seconds = query->column_double(2);
  stats.feature_bytes = query->column_int(3);
  std::error_code ec;
  const auto size = std::filesystem::file_size(path(), ec);
  stats.file_bytes = ec ? 0 : static_cast<std::int64_t>(size);
  return stats;
}

Expected<std::optional<std::string>> Index::query_skeleton_json() const {
  auto query = db_.prepare(
      "SELECT definition FROM skeletons WHERE name = "
      "(SELECT value FROM meta WHERE key = 'query_skeleton') "
      // The skeleton chosen first, its definition read once: grouping rows that carry
      // the definitions (kilobytes each) cost 30-40 ms at 1,300 clips.
      "UNION ALL SELECT definition FROM skeletons WHERE id = (SELECT c.skeleton_id FROM clips c "
      "GROUP BY c.subject ORDER BY COUNT(*) DESC, c.subject LIMIT 1) "
      "LIMIT 1");
  if (!query) return query.take_error();
  auto row = query->step();
  if (!row) return row.take_error();
  if (!*row) return std::optional<std::string>{};
  return std::optional<std::string>{query->column_text(0)};
}

Expected<std::vector<SkeletonEntry>> Index::skeletons() const {
  const std::string file = path().string();  // RowRef points into it
  auto query = db_.prepare(
      // Counted first, then joined: grouping rows that carry each skeleton's definition
      // sorted kilobytes per behaviour (80 ms at 2,100 behaviours, against 10).
      "SELECT s.id, s.name, s.definition, n.behaviors FROM skeletons s JOIN "
      "(SELECT c.skeleton_id AS id, COUNT(*) AS behaviors FROM clips c JOIN behaviors b ON b.clip_id = c.id "
      "GROUP BY c.skeleton_id) n ON n.id = s.id ORDER BY s.id");
  if (!query) return query.take_error();
  std::vector<SkeletonEntry> out;
  for (;;) {
    auto row = query->step();
    if (!row) return row.take_error();
    if (!*row) break;
    RowReader r(*query, RowRef{file, "skeletons", query->column_int(0)});
    SkeletonEntry entry{r.integer(0, "id"), r.text(1), r.text(2), static_cast<int>(r.integer(3, "id", 0, INT_MAX))};
    if (r.error) return *r.error;
    out.push_back(std::move(entry));
  }
  return out;
}

Status Index::set_descriptions(const std::vector<DescriptionChange>& changes) {
  if (changes.empty()) return ok();
  return sql::transaction(db_, [&]() -> Status {
    auto clip = db_.prepare("UPDATE clips SET description = ? WHERE id = ?");
    if (!clip) return clip.take_error();
    auto behavior = db_.prepare("UPDATE behaviors SET description = ? WHERE id = ?");
    if (!behavior) return behavior.take_error();
    for (const DescriptionChange& change : changes) {
      clip->reset();
      clip->bind(1, change.clip).bind(2, change.clip_id);
      if (auto done = clip->run(); !done) return done;
      for (const auto& [id, text] : change.behaviors) {
        behavior->reset();
        behavior->bind(1, text).bind(2, id);
        if (auto done = behavior->run(); !done) return done;
      }
    }
    return ok();
  });
}

Status Index::set_query_skeleton(const std::string& skeleton_name) {
  auto exists = db_.prepare("SELECT 1 FROM skeletons WHERE name = ?");
  if (!exists) return exists.take_error();
  exists->bind(1, skeleton_name);
  auto row = exists->step();
  if (!row) return row.take_error();
  if (!*row) {
    return make_error(ErrorKind::usage, "no skeleton named '{}' in the index", skeleton_name);
  }
  exists = sql::Statement{};
  return changing_transaction(db_, [&]() -> Status {
    auto set = db_.prepare("INSERT OR REPLACE INTO meta(key, value) VALUES ('query_skeleton', ?)");
    if (!set) return set.take_error();
    set->bind(1, skeleton_name);
    return set->run();
  });
}

}  // namespace ps
