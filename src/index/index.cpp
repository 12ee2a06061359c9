#include "index/index.hpp"

#include <cstring>

#include <unistd.h>

#include "core/hash.hpp"

namespace ps {

namespace {

constexpr const char* kSchema = R"sql(
CREATE TABLE meta (
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
);
CREATE TABLE skeletons (
  id         INTEGER PRIMARY KEY,
  name       TEXT NOT NULL,
  hash       TEXT NOT NULL UNIQUE,
  definition TEXT NOT NULL          -- JSON: joints with name, parent, offset_m
);
CREATE TABLE clips (
  id           INTEGER PRIMARY KEY,
  path         TEXT NOT NULL UNIQUE,
  content_hash TEXT NOT NULL,
  format       TEXT NOT NULL,
  fps          REAL NOT NULL,
  frames       INTEGER NOT NULL,
  skeleton_id  INTEGER NOT NULL REFERENCES skeletons(id),
  subject      TEXT NOT NULL,
  description  TEXT NOT NULL
);
CREATE TABLE behaviors (
  id          INTEGER PRIMARY KEY,
  clip_id     INTEGER NOT NULL REFERENCES clips(id) ON DELETE CASCADE,
  start_frame INTEGER NOT NULL,     -- source frames, end exclusive
  end_frame   INTEGER NOT NULL,
  description TEXT NOT NULL
);
CREATE INDEX behaviors_by_clip ON behaviors(clip_id);
CREATE TABLE behavior_features (
  behavior_id INTEGER PRIMARY KEY REFERENCES behaviors(id) ON DELETE CASCADE,
  frames      INTEGER NOT NULL,     -- at meta.feature_fps
  dims        INTEGER NOT NULL,
  data        BLOB NOT NULL         -- float32 little-endian, frames x dims row-major
);
CREATE TABLE behavior_pca (
  behavior_id INTEGER PRIMARY KEY REFERENCES behaviors(id) ON DELETE CASCADE,
  dims        INTEGER NOT NULL,
  components  INTEGER NOT NULL,
  mean        BLOB NOT NULL,        -- float32 x dims
  basis       BLOB NOT NULL,        -- float32 dims x components, column-major
  variances   BLOB NOT NULL         -- float32 x components, descending
);
CREATE TABLE behavior_jvh (
  behavior_id INTEGER PRIMARY KEY REFERENCES behaviors(id) ON DELETE CASCADE,
  histogram   BLOB NOT NULL         -- float32 x dims (equation 7)
);
)sql";

// Added in schema version 2; version 1 files get it when opened for writing.
constexpr const char* kGplvmSchema = R"sql(
CREATE TABLE IF NOT EXISTS behavior_gplvm (
  behavior_id INTEGER PRIMARY KEY REFERENCES behaviors(id) ON DELETE CASCADE,
  settings    TEXT NOT NULL,        -- training settings; other settings mean retrain
  points      INTEGER NOT NULL,     -- N training frames
  latent_dims INTEGER NOT NULL,     -- q
  frames      BLOB NOT NULL,        -- int32 x N: behaviour frames (at feature_fps) trained on
  latent      BLOB NOT NULL,        -- float64 N x q, column-major
  kernel      BLOB NOT NULL,        -- float64 x 4: rbf variance, inverse width, bias, noise
  log_likelihood REAL NOT NULL      -- of equation 4 at the optimum
);
)sql";

std::span<const std::byte> bytes_of(const float* data, Eigen::Index count) {
  return {reinterpret_cast<const std::byte*>(data), static_cast<std::size_t>(count) * sizeof(float)};
}

bool copy_floats(std::span<const std::byte> blob, float* out, Eigen::Index count) {
  if (blob.size() != static_cast<std::size_t>(count) * sizeof(float)) return false;
  if (count > 0) std::memcpy(out, blob.data(), blob.size());
  return true;
}

Status configure(const sql::Database& db, bool writable) {
  if (auto status = db.exec("PRAGMA foreign_keys = ON"); !status) return status;
  if (writable) {
    if (auto status = db.exec("PRAGMA journal_mode = WAL"); !status) return status;
    if (auto status = db.exec("PRAGMA synchronous = NORMAL"); !status) return status;
  }
  return ok();
}

}  // namespace

Expected<Index> create_index(const std::filesystem::path& path, double feature_fps) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    return file_error(ErrorKind::io, path.string(), "already exists");
  }
  // Built under a temporary name and renamed into place, so that a crash never
  // leaves an empty file that is not yet an index.
  auto building = path;
  building += fmt::format(".new-{}", ::getpid());
  auto db = sql::Database::open(building, sql::Database::Mode::read_write_create);
  if (!db) return db.take_error();
  auto discard = [&](Error error) {
    static_cast<void>(db->close());
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
      std::error_code ignored;
      std::filesystem::remove(building.string() + suffix, ignored);
    }
    error.file = path.string();
    return error;
  };
  const auto created = sql::transaction(*db, [&]() -> Status {
    if (auto status = db->exec(kSchema); !status) return status;
    if (auto status = db->exec(kGplvmSchema); !status) return status;
    auto insert = db->prepare("INSERT INTO meta(key, value) VALUES ('feature_fps', ?)");
    if (!insert) return insert.take_error();
    insert->bind(1, fmt::format("{}", feature_fps));
    if (auto status = insert->run(); !status) return status;
    return db->exec(fmt::format("PRAGMA user_version = {}", kIndexSchemaVersion));
  });
  if (!created) return discard(created.error());
  if (auto closed = db->close(); !closed) return discard(closed.error());
  std::filesystem::rename(building, path, ec);
  if (ec) return discard(file_error(ErrorKind::io, std::string(), "cannot create: {}", ec.message()));
  return Index::open(path, true);
}

Expected<Index> Index::open(const std::filesystem::path& path, bool writable) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    if (!writable) {
      return file_error(ErrorKind::io, path.string(), "no such index (create it with `puppetsearch import`)");
    }
    return create_index(path, 30.0);
  }
  auto db = sql::Database::open(path, sql::Database::Mode::read_write);
  if (!db && !writable) db = sql::Database::open(path, sql::Database::Mode::read_only);
  if (!db) return db.take_error();
  if (!writable) {
    if (auto status = db->exec("PRAGMA query_only = 1"); !status) return status.take_error();
  }
  auto version = db->prepare("PRAGMA user_version");
  if (!version) return version.take_error();
  auto row = version->step();
  if (!row) return row.take_error();
  const auto found_version = *row ? version->column_int(0) : 0;
  version = sql::Statement{};
  if (found_version > kIndexSchemaVersion) {
    return file_error(ErrorKind::unsupported, path.string(), "index schema version {} is newer than this program's {}; "
                             "use a newer puppetsearch or rebuild with `import --rebuild`",
                             found_version, kIndexSchemaVersion);
  }
  auto has_meta = db->prepare("SELECT value FROM meta WHERE key = 'feature_fps'");
  if (found_version < 1 || !has_meta) {
    return file_error(ErrorKind::bad_input, path.string(), "not a puppetsearch index (no schema version); pass another --db file or "
                 "rebuild it with `import --rebuild`");
  }
  if (auto status = configure(*db, writable); !status) return status.take_error();
  if (writable && found_version < kIndexSchemaVersion) {
    // Version 1 -> 2 only adds the GP-LVM table; readers of version 1 files see no
    // GP-LVM models.
    auto migrated = sql::transaction(*db, [&]() -> Status {
      if (auto status = db->exec(kGplvmSchema); !status) return status;
      return db->exec(fmt::format("PRAGMA user_version = {}", kIndexSchemaVersion));
    });
    if (!migrated) return migrated.take_error();
  }
  Index index;
  auto fps_row = has_meta->step();
  if (!fps_row) return fps_row.take_error();
  if (*fps_row) index.feature_fps_ = std::stod(has_meta->column_text(0));
  has_meta = sql::Statement{};
  index.db_ = std::move(*db);
  return index;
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
  const auto status = sql::transaction(db_, [&]() -> Status {
    auto remove = db_.prepare("DELETE FROM clips WHERE path = ?");
    if (!remove) return remove.take_error();
    remove->bind(1, record.clip.path);
    if (auto done = remove->run(); !done) return done;

    const std::string skeleton_hash = hex64(fnv1a(record.skeleton_json));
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
        "INSERT INTO behavior_features(behavior_id, frames, dims, data) VALUES (?, ?, ?, ?)");
    auto pca = db_.prepare(
        "INSERT INTO behavior_pca(behavior_id, dims, components, mean, basis, variances) "
        "VALUES (?, ?, ?, ?, ?, ?)");
    auto jvh = db_.prepare("INSERT INTO behavior_jvh(behavior_id, histogram) VALUES (?, ?)");
    if (!behavior) return behavior.take_error();
    if (!features) return features.take_error();
    if (!pca) return pca.take_error();
    if (!jvh) return jvh.take_error();
    for (const BehaviorData& b : record.behaviors) {
      behavior->bind(1, clip_id).bind(2, std::int64_t{b.start_frame})
          .bind(3, std::int64_t{b.end_frame}).bind(4, c.description);
      if (auto done = behavior->run(); !done) return done;
      const std::int64_t id = db_.last_insert_id();
      features->bind(1, id).bind(2, std::int64_t{b.features.rows()})
          .bind(3, std::int64_t{b.features.cols()})
          .bind_blob(4, bytes_of(b.features.data(), b.features.size()));
      if (auto done = features->run(); !done) return done;
      pca->bind(1, id).bind(2, std::int64_t{b.pca.dims()}).bind(3, std::int64_t{b.pca.components()})
          .bind_blob(4, bytes_of(b.pca.mean.data(), b.pca.mean.size()))
          .bind_blob(5, bytes_of(b.pca.basis.data(), b.pca.basis.size()))
          .bind_blob(6, bytes_of(b.pca.variances.data(), b.pca.variances.size()));
      if (auto done = pca->run(); !done) return done;
      jvh->bind(1, id).bind_blob(2, bytes_of(b.velocity_histogram.data(), b.velocity_histogram.size()));
      if (auto done = jvh->run(); !done) return done;
    }
    return ok();
  });
  if (!status) return Error(status.error());
  return clip_id;
}

Status Index::remove_clip(const std::string& path) {
  auto remove = db_.prepare("DELETE FROM clips WHERE path = ?");
  if (!remove) return remove.take_error();
  remove->bind(1, path);
  return remove->run();
}

Expected<std::vector<ClipEntry>> Index::clips() const {
  auto query = db_.prepare(
      "SELECT c.id, c.path, c.content_hash, c.format, c.fps, c.frames, s.name, c.subject, "
      "c.description FROM clips c JOIN skeletons s ON s.id = c.skeleton_id ORDER BY c.id");
  if (!query) return query.take_error();
  std::vector<ClipEntry> out;
  for (;;) {
    auto row = query->step();
    if (!row) return row.take_error();
    if (!*row) break;
    out.push_back(ClipEntry{query->column_int(0), query->column_text(1), query->column_text(2),
                            query->column_text(3), query->column_double(4),
                            static_cast<int>(query->column_int(5)), query->column_text(6),
                            query->column_text(7), query->column_text(8)});
  }
  return out;
}

Expected<std::vector<BehaviorEntry>> Index::behaviors() const {
  auto query = db_.prepare(
      "SELECT b.id, b.clip_id, c.path, b.start_frame, b.end_frame, c.fps, b.description, "
      "c.skeleton_id FROM behaviors b JOIN clips c ON c.id = b.clip_id ORDER BY b.id");
  if (!query) return query.take_error();
  std::vector<BehaviorEntry> out;
  for (;;) {
    auto row = query->step();
    if (!row) return row.take_error();
    if (!*row) break;
    out.push_back(BehaviorEntry{query->column_int(0), query->column_int(1), query->column_text(2),
                                static_cast<int>(query->column_int(3)),
                                static_cast<int>(query->column_int(4)), query->column_double(5),
                                query->column_text(6),
                                query->column_int(7)});
  }
  return out;
}

Expected<BehaviorData> Index::behavior_data(std::int64_t behavior_id) const {
  auto query = db_.prepare(
      "SELECT b.start_frame, b.end_frame, f.frames, f.dims, f.data, p.dims, p.components, "
      "p.mean, p.basis, p.variances, j.histogram FROM behaviors b "
      "JOIN behavior_features f ON f.behavior_id = b.id "
      "JOIN behavior_pca p ON p.behavior_id = b.id "
      "JOIN behavior_jvh j ON j.behavior_id = b.id WHERE b.id = ?");
  if (!query) return query.take_error();
  query->bind(1, behavior_id);
  auto row = query->step();
  if (!row) return row.take_error();
  if (!*row) return make_error(ErrorKind::usage, "no behaviour with id {} in the index", behavior_id);
  BehaviorData data;
  data.start_frame = static_cast<int>(query->column_int(0));
  data.end_frame = static_cast<int>(query->column_int(1));
  const auto frames = query->column_int(2);
  const auto dims = query->column_int(3);
  const auto pca_dims = query->column_int(5);
  const auto components = query->column_int(6);
  const bool sane = frames >= 0 && dims > 0 && dims <= 4096 && pca_dims == dims &&
                    components >= 0 && components <= dims;
  if (!sane) {
    return file_error(ErrorKind::bad_input, path().string(), "behaviour {} has corrupt shapes", behavior_id);
  }
  data.features.resize(frames, dims);
  data.pca.mean.resize(dims);
  data.pca.basis.resize(dims, components);
  data.pca.variances.resize(components);
  data.velocity_histogram.resize(dims);
  const bool copied = copy_floats(query->column_blob(4), data.features.data(), data.features.size()) &&
                      copy_floats(query->column_blob(7), data.pca.mean.data(), dims) &&
                      copy_floats(query->column_blob(8), data.pca.basis.data(), data.pca.basis.size()) &&
                      copy_floats(query->column_blob(9), data.pca.variances.data(), components) &&
                      copy_floats(query->column_blob(10), data.velocity_histogram.data(), dims);
  if (!copied) {
    return file_error(ErrorKind::bad_input, path().string(), "behaviour {} has blobs of the wrong size", behavior_id);
  }
  return data;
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
      "UNION ALL SELECT * FROM (SELECT s.definition FROM clips c JOIN skeletons s "
      "ON s.id = c.skeleton_id GROUP BY c.subject ORDER BY COUNT(*) DESC, c.subject LIMIT 1) "
      "LIMIT 1");
  if (!query) return query.take_error();
  auto row = query->step();
  if (!row) return row.take_error();
  if (!*row) return std::optional<std::string>{};
  return std::optional<std::string>{query->column_text(0)};
}

Expected<std::vector<SkeletonEntry>> Index::skeletons() const {
  auto query = db_.prepare(
      "SELECT s.id, s.name, s.definition, COUNT(b.id) FROM skeletons s "
      "JOIN clips c ON c.skeleton_id = s.id JOIN behaviors b ON b.clip_id = c.id "
      "GROUP BY s.id ORDER BY s.id");
  if (!query) return query.take_error();
  std::vector<SkeletonEntry> out;
  for (;;) {
    auto row = query->step();
    if (!row) return row.take_error();
    if (!*row) break;
    out.push_back(SkeletonEntry{query->column_int(0), query->column_text(1), query->column_text(2),
                                static_cast<int>(query->column_int(3))});
  }
  return out;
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
  auto set = db_.prepare("INSERT OR REPLACE INTO meta(key, value) VALUES ('query_skeleton', ?)");
  if (!set) return set.take_error();
  set->bind(1, skeleton_name);
  return set->run();
}

}  // namespace ps
