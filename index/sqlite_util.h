// Thin helpers over the SQLite3 C API for the catalog (internal to index/):
// result codes as Status, prepared statements whose values are always
// bound, and BEGIN IMMEDIATE transactions that roll back unless committed.
#ifndef MOTIONDB_INDEX_SQLITE_UTIL_H_
#define MOTIONDB_INDEX_SQLITE_UTIL_H_

#include <sqlite3.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "core/base/status.h"

namespace motiondb {

// Maps a SQLite result code onto a Status carrying `msg`.
Status StatusFor(int rc, std::string msg);
// "<what>: <SQLite's message>".
Status FromSqlite(sqlite3* db, int rc, const std::string& what);
// Fixed SQL only (no values): schema, pragmas, transaction control.
Status Exec(sqlite3* db, const char* sql, const std::string& what);
// Runs fixed SQL returning one integer (a pragma or a count).
Status QueryInt(sqlite3* db, const char* sql, int64_t* value);

// A prepared statement; values are always bound, never spliced into SQL.
class Stmt {
 public:
  explicit Stmt(sqlite3* db) : db_(db) {}
  ~Stmt() { sqlite3_finalize(stmt_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Status Prepare(const char* sql, const std::string& what) {
    what_ = what;
    int rc = sqlite3_prepare_v2(db_, sql, -1, &stmt_, nullptr);
    if (rc != SQLITE_OK) return FromSqlite(db_, rc, what_);
    return Status::OK();
  }

  Status BindText(int i, const std::string& v) {
    return Check(sqlite3_bind_text(stmt_, i, v.data(),
                                   static_cast<int>(v.size()),
                                   SQLITE_TRANSIENT));
  }
  // Empty strings become NULL (for UNIQUE columns where "" means unknown).
  Status BindTextOrNull(int i, const std::string& v) {
    if (v.empty()) return Check(sqlite3_bind_null(stmt_, i));
    return BindText(i, v);
  }
  Status BindNull(int i) { return Check(sqlite3_bind_null(stmt_, i)); }
  Status BindBlob(int i, const std::string& bytes) {
    // zeroblob-free: an empty blob is a zero-length non-NULL value.
    return Check(sqlite3_bind_blob64(stmt_, i, bytes.data(), bytes.size(),
                                     SQLITE_TRANSIENT));
  }
  Status BindInt(int i, int64_t v) {
    return Check(sqlite3_bind_int64(stmt_, i, v));
  }
  // NaN is stored as NULL.
  Status BindDouble(int i, double v) {
    if (std::isnan(v)) return Check(sqlite3_bind_null(stmt_, i));
    return Check(sqlite3_bind_double(stmt_, i, v));
  }

  // Sets *row to whether a row is available; errors name the statement.
  Status Step(bool* row) {
    int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) {
      *row = true;
      return Status::OK();
    }
    *row = false;
    if (rc == SQLITE_DONE) return Status::OK();
    return FromSqlite(db_, rc, what_);
  }
  // Makes the statement ready to be bound and run again.
  Status Reset() {
    sqlite3_reset(stmt_);  // reports the last step's error, already handled
    return Check(sqlite3_clear_bindings(stmt_));
  }
  // For statements that return no rows.
  Status Run() {
    bool row = false;
    return Step(&row);
  }

  int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }
  double Double(int col) const {
    if (sqlite3_column_type(stmt_, col) == SQLITE_NULL)
      return std::numeric_limits<double>::quiet_NaN();
    return sqlite3_column_double(stmt_, col);
  }
  std::string Text(int col) const {
    const unsigned char* p = sqlite3_column_text(stmt_, col);
    int n = sqlite3_column_bytes(stmt_, col);
    return p == nullptr ? std::string()
                        : std::string(reinterpret_cast<const char*>(p),
                                      static_cast<size_t>(n));
  }
  std::string Blob(int col) const {
    const void* p = sqlite3_column_blob(stmt_, col);
    int n = sqlite3_column_bytes(stmt_, col);
    return p == nullptr ? std::string()
                        : std::string(static_cast<const char*>(p),
                                      static_cast<size_t>(n));
  }
  bool IsNull(int col) const {
    return sqlite3_column_type(stmt_, col) == SQLITE_NULL;
  }

 private:
  Status Check(int rc) {
    if (rc == SQLITE_OK) return Status::OK();
    return FromSqlite(db_, rc, what_ + " (binding a value)");
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string what_;
};

// BEGIN IMMEDIATE ... COMMIT; rolls back unless committed.
class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db) {}
  ~Transaction() {
    if (active_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  Status Begin(const std::string& what) {
    MOTIONDB_RETURN_IF_ERROR(
        Exec(db_, "BEGIN IMMEDIATE", what + ": starting a transaction"));
    active_ = true;
    return Status::OK();
  }
  Status Commit(const std::string& what) {
    MOTIONDB_RETURN_IF_ERROR(Exec(db_, "COMMIT", what + ": committing"));
    active_ = false;
    return Status::OK();
  }

 private:
  sqlite3* db_;
  bool active_ = false;
};

}  // namespace motiondb

#endif  // MOTIONDB_INDEX_SQLITE_UTIL_H_
