// The index file itself: its schema, creation, opening (the reader's mode chosen by
// what may be written), the check that its tables are the ones this program writes,
// and the migration of older versions.
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "index/index.hpp"
#include "index/index_rows.hpp"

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
  data        BLOB NOT NULL,        -- float32 little-endian, frames x dims row-major
  checksum    INTEGER NOT NULL      -- index_rows.hpp: of frames, dims, data
);
CREATE TABLE behavior_pca (
  behavior_id INTEGER PRIMARY KEY REFERENCES behaviors(id) ON DELETE CASCADE,
  dims        INTEGER NOT NULL,
  components  INTEGER NOT NULL,
  mean        BLOB NOT NULL,        -- float32 x dims
  basis       BLOB NOT NULL,        -- float32 dims x components, column-major
  variances   BLOB NOT NULL,        -- float32 x components, descending
  checksum    INTEGER NOT NULL
);
CREATE TABLE behavior_jvh (
  behavior_id INTEGER PRIMARY KEY REFERENCES behaviors(id) ON DELETE CASCADE,
  histogram   BLOB NOT NULL,        -- float32 x dims (equation 7)
  checksum    INTEGER NOT NULL
);
)sql";

// Added in schema version 2 (the checksum in 3); older files get it when opened for writing.
constexpr const char* kGplvmSchema = R"sql(
CREATE TABLE IF NOT EXISTS behavior_gplvm (
  behavior_id INTEGER PRIMARY KEY REFERENCES behaviors(id) ON DELETE CASCADE,
  settings    TEXT NOT NULL,        -- training settings; other settings mean retrain
  points      INTEGER NOT NULL,     -- N training frames
  latent_dims INTEGER NOT NULL,     -- q
  frames      BLOB NOT NULL,        -- int32 x N: behaviour frames (at feature_fps) trained on
  latent      BLOB NOT NULL,        -- float64 N x q, column-major
  kernel      BLOB NOT NULL,        -- float64 x 4: rbf variance, inverse width, bias, noise
  log_likelihood REAL NOT NULL,     -- of equation 4 at the optimum
  checksum    INTEGER NOT NULL
);
)sql";

// Every column the program reads, by table: an index lacking one is not as it wrote it.
struct TableColumns {
  const char* table;
  std::vector<const char*> columns;
};
const std::vector<TableColumns>& required_columns() {
  static const std::vector<TableColumns> tables = {
      {"meta", {"key", "value"}},
      {"skeletons", {"id", "name", "hash", "definition"}},
      {"clips", {"id", "path", "content_hash", "format", "fps", "frames", "skeleton_id", "subject", "description"}},
      {"behaviors", {"id", "clip_id", "start_frame", "end_frame", "description"}},
      {"behavior_features", {"behavior_id", "frames", "dims", "data", "checksum"}},
      {"behavior_pca", {"behavior_id", "dims", "components", "mean", "basis", "variances", "checksum"}},
      {"behavior_jvh", {"behavior_id", "histogram", "checksum"}},
      {"behavior_gplvm", {"behavior_id", "settings", "points", "latent_dims", "frames", "latent", "kernel",
                          "log_likelihood", "checksum"}},
  };
  return tables;
}

Expected<std::vector<std::string>> columns_of(const sql::Database& db, const char* table) {
  auto query = db.prepare("SELECT name FROM pragma_table_info(?)");
  if (!query) return query.take_error();
  query->bind(1, std::string_view(table));
  std::vector<std::string> out;
  for (;;) {
    auto row = query->step();
    if (!row) return row.take_error();
    if (!*row) break;
    out.push_back(query->column_text(0));
  }
  return out;
}

Status check_tables(const sql::Database& db) {
  for (const auto& [table, columns] : required_columns()) {
    auto found = columns_of(db, table);
    if (!found) return found.take_error();
    if (found->empty()) {
      return file_error(ErrorKind::bad_input, db.path().string(),
                        "corrupt index: table {} is missing (rebuild it with `import --rebuild`)", table);
    }
    for (const char* column : columns) {
      if (std::find(found->begin(), found->end(), column) == found->end()) {
        return file_error(ErrorKind::bad_input, db.path().string(),
                          "corrupt index: table {} has no column {} (rebuild it with `import --rebuild`)",
                          table, column);
      }
    }
  }
  return ok();
}

// Computes `checksum` of every row of one table from its other columns.
template <typename Checksum>
Status fill_checksums(const sql::Database& db, const char* select, const char* table, Checksum checksum) {
  auto query = db.prepare(select);
  if (!query) return query.take_error();
  std::vector<std::pair<std::int64_t, std::int64_t>> sums;
  for (;;) {
    auto row = query->step();
    if (!row) return row.take_error();
    if (!*row) break;
    sums.emplace_back(query->column_int(0), checksum(*query));
  }
  query = sql::Statement{};
  auto update = db.prepare(fmt::format("UPDATE {} SET checksum = ? WHERE behavior_id = ?", table));
  if (!update) return update.take_error();
  for (const auto& [id, sum] : sums) {
    update->bind(1, sum).bind(2, id);
    if (auto done = update->run(); !done) return done;
  }
  return ok();
}

// Version 1 -> 2 added behavior_gplvm; 2 -> 3 the checksums, computed here from the
// stored rows (one pass over the blobs: seconds for thousands of behaviours).
Status migrate(const sql::Database& db) {
  return sql::transaction(db, [&]() -> Status {
    if (auto status = db.exec(kGplvmSchema); !status) return status;
    for (const char* table : {"behavior_features", "behavior_pca", "behavior_jvh", "behavior_gplvm"}) {
      auto columns = columns_of(db, table);
      if (!columns) return columns.take_error();
      if (std::find(columns->begin(), columns->end(), "checksum") != columns->end()) continue;
      if (auto status = db.exec(fmt::format("ALTER TABLE {} ADD COLUMN checksum INTEGER NOT NULL DEFAULT 0", table));
          !status) {
        return status;
      }
    }
    if (auto status = check_tables(db); !status) return status;
    using S = sql::Statement;
    auto filled = fill_checksums(db, "SELECT behavior_id, frames, dims, data FROM behavior_features",
                                 "behavior_features", [](const S& s) {
                                   return features_checksum(s.column_int(1), s.column_int(2), s.column_blob(3));
                                 });
    if (!filled) return filled;
    filled = fill_checksums(db, "SELECT behavior_id, dims, components, mean, basis, variances FROM behavior_pca",
                            "behavior_pca", [](const S& s) {
                              return pca_checksum(s.column_int(1), s.column_int(2), s.column_blob(3),
                                                  s.column_blob(4), s.column_blob(5));
                            });
    if (!filled) return filled;
    filled = fill_checksums(db, "SELECT behavior_id, histogram FROM behavior_jvh", "behavior_jvh",
                            [](const S& s) { return jvh_checksum(s.column_blob(1)); });
    if (!filled) return filled;
    filled = fill_checksums(
        db, "SELECT behavior_id, settings, points, latent_dims, frames, latent, kernel, log_likelihood "
            "FROM behavior_gplvm",
        "behavior_gplvm", [](const S& s) {
          return gplvm_checksum(s.column_text(1), s.column_int(2), s.column_int(3), s.column_blob(4),
                                s.column_blob(5), s.column_blob(6), s.column_double(7));
        });
    if (!filled) return filled;
    return db.exec(fmt::format("PRAGMA user_version = {}", kIndexSchemaVersion));
  });
}

Status configure(const sql::Database& db, bool writable) {
  if (auto status = db.exec("PRAGMA foreign_keys = ON"); !status) return status;
  if (writable) {
    if (auto status = db.exec("PRAGMA journal_mode = WAL"); !status) return status;
    if (auto status = db.exec("PRAGMA synchronous = NORMAL"); !status) return status;
  }
  return ok();
}

std::filesystem::path with_suffix(const std::filesystem::path& path, const char* suffix) {
  auto out = path;
  out += suffix;
  return out;
}

// How a reader opens the file. Where both the file and its folder can be written,
// read-write with query_only, as that can recover a crashed writer's WAL. Where the
// folder cannot be written, no writer can make a -wal (imports use WAL), so without
// one the file is opened immutable: no locks and no -shm to create. Otherwise
// read-only, which needs the -shm beside a -wal to exist (SQLite 3.22+).
sql::Database::Mode reader_mode(const std::filesystem::path& path) {
  const auto folder = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  const bool folder_writable = ::access(folder.c_str(), W_OK) == 0;
  if (folder_writable && ::access(path.c_str(), W_OK) == 0) return sql::Database::Mode::read_write;
  std::error_code ec;
  const auto wal = std::filesystem::file_size(with_suffix(path, "-wal"), ec);
  if (!folder_writable && (ec || wal == 0)) return sql::Database::Mode::immutable;
  return sql::Database::Mode::read_only;
}

}  // namespace

Expected<Index> create_index(const std::filesystem::path& path, double feature_fps) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    return file_error(ErrorKind::io, path.string(), "already exists");
  }
  // Built under a temporary name and moved into place, so that a crash never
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
  // link, not rename: never replaces an index another process created meanwhile (and
  // may have open, with its -wal and -shm).
  if (::link(building.c_str(), path.c_str()) == 0) {
    std::filesystem::remove(building, ec);
  } else if (errno == EPERM || errno == ENOTSUP || errno == ENOSYS) {
    // A file system without hard links: rename (imports hold the lock, index_lock.hpp).
    std::filesystem::rename(building, path, ec);
    if (ec) return discard(file_error(ErrorKind::io, std::string(), "cannot create: {}", ec.message()));
  } else {
    const int code = errno;
    return discard(file_error(ErrorKind::io, std::string(), "cannot create: {}", std::strerror(code)));
  }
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
  if (writable) {
    auto db = sql::Database::open(path, sql::Database::Mode::read_write);
    if (!db) return db.take_error();
    return finish_open(std::move(*db), true);
  }
  auto mode = reader_mode(path);
  auto db = sql::Database::open(path, mode);
  if (!db && mode == sql::Database::Mode::read_write) {
    mode = sql::Database::Mode::read_only;
    db = sql::Database::open(path, mode);
  }
  if (!db) return db.take_error();
  if (mode == sql::Database::Mode::read_write) {
    if (auto status = db->exec("PRAGMA query_only = 1"); !status) return status.take_error();
  }
  auto index = finish_open(std::move(*db), false);
  if (!index && mode == sql::Database::Mode::read_only && index.error().kind == ErrorKind::io) {
    return with_context(index.take_error(),
                        "the index cannot be written and has a write-ahead log (-wal) left by an "
                        "unfinished write; open it once where it can be written, or copy it with its -wal");
  }
  return index;
}

Expected<Index> Index::open_immutable(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return file_error(ErrorKind::io, path.string(), "no such index");
  auto db = sql::Database::open(path, sql::Database::Mode::immutable);
  if (!db) return db.take_error();
  return finish_open(std::move(*db), false);
}

Expected<Index> Index::finish_open(sql::Database db, bool writable) {
  const std::string file = db.path().string();
  auto version = db.prepare("PRAGMA user_version");
  if (!version) return version.take_error();
  auto row = version->step();
  if (!row) return row.take_error();
  const auto found_version = *row ? version->column_int(0) : 0;
  version = sql::Statement{};
  if (found_version > kIndexSchemaVersion) {
    return file_error(ErrorKind::unsupported, file, "index schema version {} is newer than this program's {}; "
                             "use a newer puppetsearch or rebuild with `import --rebuild`",
                             found_version, kIndexSchemaVersion);
  }
  auto has_meta = db.prepare("SELECT value FROM meta WHERE key = 'feature_fps'");
  if (found_version < 1 || !has_meta) {
    return file_error(ErrorKind::bad_input, file, "not a puppetsearch index (no schema version); pass another --db file or "
                 "rebuild it with `import --rebuild`");
  }
  has_meta = sql::Statement{};
  if (auto status = configure(db, writable); !status) return status.take_error();
  if (found_version < kIndexSchemaVersion) {
    if (!writable) {
      return file_error(ErrorKind::unsupported, file,
                        "index schema version {} was written by an older puppetsearch and has no "
                        "checksums; any `puppetsearch import --db {} PATH...` adds them (keeping "
                        "everything), or rebuild it with `import --rebuild`",
                        found_version, file);
    }
    if (auto migrated = migrate(db); !migrated) return migrated.take_error();
  }
  if (auto tables = check_tables(db); !tables) return tables.take_error();
  auto fps = db.prepare("SELECT value FROM meta WHERE key = 'feature_fps'");
  if (!fps) return fps.take_error();
  auto fps_row = fps->step();
  if (!fps_row) return fps_row.take_error();
  if (!*fps_row) {
    return file_error(ErrorKind::bad_input, file,
                      "corrupt index: meta has no feature_fps (rebuild it with `import --rebuild`)");
  }
  auto parsed = parse_feature_fps(fps->column_text(0), file);
  if (!parsed) return parsed.take_error();
  fps = sql::Statement{};
  Index index;
  index.feature_fps_ = *parsed;
  index.db_ = std::move(db);
  return index;
}

}  // namespace ps
