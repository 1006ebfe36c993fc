#include "index/sqlite_util.h"

#include <utility>

namespace motiondb {

Status StatusFor(int rc, std::string msg) {
  switch (rc & 0xff) {
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return Status::Corruption(std::move(msg));
    case SQLITE_NOMEM:
    case SQLITE_FULL:
      return Status::ResourceExhausted(std::move(msg));
    case SQLITE_CONSTRAINT:
      if (rc == SQLITE_CONSTRAINT_UNIQUE || rc == SQLITE_CONSTRAINT_PRIMARYKEY)
        return Status::AlreadyExists(std::move(msg));
      return Status::InvalidArgument(std::move(msg));
    default:
      return Status::IOError(std::move(msg));
  }
}

Status FromSqlite(sqlite3* db, int rc, const std::string& what) {
  return StatusFor(rc, what + ": " +
                           (db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc)));
}

Status Exec(sqlite3* db, const char* sql, const std::string& what) {
  char* err = nullptr;
  int rc = sqlite3_exec(db, sql, nullptr, nullptr, &err);
  if (rc == SQLITE_OK) return Status::OK();
  std::string msg = what + ": " + (err != nullptr ? err : sqlite3_errstr(rc));
  sqlite3_free(err);
  return StatusFor(rc, std::move(msg));
}

Status QueryInt(sqlite3* db, const char* sql, int64_t* value) {
  Stmt st(db);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(sql, std::string("reading ") + sql));
  bool row = false;
  MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
  if (!row) return Status::Internal(std::string(sql) + " returned no row");
  *value = st.Int(0);
  return Status::OK();
}

}  // namespace motiondb
