// A thin RAII layer over SQLite's C API that turns its failures into ps::Error:
// SQLITE_FULL, READONLY, CANTOPEN, IOERR and PERM are I/O errors; NOTADB and CORRUPT
// mean the file is not a usable index (bad input), and so do SQL errors (a missing
// table or column, a mismatched type, a broken constraint): this program's statements
// are fixed, so on an opened index they mean the file is not as it wrote it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "core/error.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace ps::sql {

class Database;

class Statement {
 public:
  Statement() = default;
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  // Binding is 1-based, as in SQLite.
  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, double value);
  Statement& bind(int index, std::string_view text);
  Statement& bind_blob(int index, std::span<const std::byte> bytes);
  Statement& bind_null(int index);

  // True while a row is available; false when done. An error ends the statement.
  Expected<bool> step();
  Status run();  // step until done
  void reset();

  std::int64_t column_int(int column) const;
  double column_double(int column) const;
  std::string column_text(int column) const;
  std::span<const std::byte> column_blob(int column) const;
  bool column_is_null(int column) const;
  enum class Type { integer, real, text, blob, null };
  Type column_type(int column) const;

 private:
  friend class Database;
  Statement(sqlite3_stmt* statement, const Database* database)
      : statement_(statement), database_(database) {}
  sqlite3_stmt* statement_ = nullptr;
  const Database* database_ = nullptr;
};

class Database {
 public:
  // read_write opens an existing file only. Readers use it too (with PRAGMA
  // query_only): after a writer crashed, a strictly read-only connection cannot
  // recover the WAL and fails until some writer opens the file. immutable opens it
  // read-only without locks or a -shm file (SQLite's immutable=1): only for a file
  // nothing can write, e.g. in a folder that is not writable, with no -wal.
  enum class Mode { read_only, read_write, read_write_create, immutable };

  static Expected<Database> open(const std::filesystem::path& path, Mode mode);
  Database() = default;
  Database(Database&& other) noexcept;
  Database& operator=(Database&& other) noexcept;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  ~Database();

  Expected<Statement> prepare(std::string_view sql) const;
  Status exec(std::string_view sql) const;  // one or more statements, no results
  std::int64_t last_insert_id() const;
  const std::filesystem::path& path() const { return path_; }

  // Closes now, reporting any failure (the destructor closes silently).
  Status close();

  Error error(std::string_view what) const;  // the connection's last error as ps::Error

 private:
  sqlite3* db_ = nullptr;
  std::filesystem::path path_;
};

// Runs `body` inside BEGIN IMMEDIATE ... COMMIT, rolling back on any error.
template <typename Body>
Status transaction(const Database& db, Body&& body) {
  if (auto begun = db.exec("BEGIN IMMEDIATE"); !begun) return begun;
  Status result = body();
  if (!result) {
    (void)db.exec("ROLLBACK");
    return result;
  }
  if (auto committed = db.exec("COMMIT"); !committed) {
    (void)db.exec("ROLLBACK");
    return committed;
  }
  return ok();
}

}  // namespace ps::sql
