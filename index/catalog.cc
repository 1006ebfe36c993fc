// Catalog over the SQLite3 C API.
//
// Durability: WAL journal with synchronous=FULL. Under WAL, NORMAL never
// corrupts the database but may lose the last commits on power loss; FULL
// syncs the WAL on every commit, so a PutMotion that returned OK survives
// a power cut. One fsync per motion is negligible next to fitting it
// (seconds), so we take the stronger guarantee.
#include "index/catalog.h"

#include <sqlite3.h>

#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <limits>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "core/features/features.h"
#include "index/blob_codec.h"
#include "index/catalog_rows.h"
#include "index/catalog_schema.h"
#include "index/sqlite_util.h"

namespace motiondb {
namespace {

// Loads the motion selected by `sql` (one bound parameter, `bind`).
template <typename BindFn>
Status LoadMotion(sqlite3* db, const std::string& sql, const std::string& what,
                  BindFn bind, StoredMotion* m) {
  Stmt st(db);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(sql.c_str(), "reading " + what));
  MOTIONDB_RETURN_IF_ERROR(bind(&st));
  bool row = false;
  MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
  if (!row) return Status::NotFound(what + " not found");
  MOTIONDB_RETURN_IF_ERROR(ReadMotionRow(st, m));
  return LoadSegments(db, m);
}

}  // namespace

// ---------------------------------------------------------------------------

Catalog::Catalog(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}

Catalog::~Catalog() { sqlite3_close_v2(db_); }

Status Catalog::Open(const std::string& path, std::unique_ptr<Catalog>* out) {
  sqlite3* db = nullptr;
  // FULLMUTEX: the connection itself is safe to share; Catalog also holds
  // mu_ around every call so multi-statement work is never interleaved.
  int rc = sqlite3_open_v2(path.c_str(), &db,
                           SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE |
                               SQLITE_OPEN_FULLMUTEX,
                           nullptr);
  if (rc != SQLITE_OK) {
    Status st = FromSqlite(db, rc, "opening catalog " + path);
    sqlite3_close_v2(db);
    return st;
  }
  std::unique_ptr<Catalog> catalog(new Catalog(db, path));
  sqlite3_extended_result_codes(db, 1);
  sqlite3_busy_timeout(db, 5000);  // other processes holding the write lock

  // journal_mode answers with the mode in effect ("memory" for :memory:).
  {
    Stmt st(db);
    MOTIONDB_RETURN_IF_ERROR(
        st.Prepare("PRAGMA journal_mode = WAL", "enabling WAL on " + path));
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    const std::string mode = row ? st.Text(0) : "";
    if (mode != "wal" && mode != "memory") {
      return Status::IOError("enabling WAL on " + path +
                             ": journal_mode is '" + mode + "'");
    }
  }
  MOTIONDB_RETURN_IF_ERROR(Exec(db, "PRAGMA synchronous = FULL",
                                "setting synchronous=FULL on " + path));
  MOTIONDB_RETURN_IF_ERROR(Exec(db, "PRAGMA foreign_keys = ON",
                                "enabling foreign keys on " + path));
  int64_t fk = 0;
  MOTIONDB_RETURN_IF_ERROR(QueryInt(db, "PRAGMA foreign_keys", &fk));
  if (fk != 1) {
    return Status::Internal("SQLite was built without foreign key support");
  }
  MOTIONDB_RETURN_IF_ERROR(MigrateCatalog(db, path));
  *out = std::move(catalog);
  return Status::OK();
}

namespace {

// The scalar columns PutMotion derives from a motion and its model.
struct MotionRowScalars {
  double fps = 0;
  int frames = 0;
  int points = 0;
  int64_t created = 0;
};

Status DeriveScalars(const StoredMotion& motion, const std::string& what,
                     MotionRowScalars* out) {
  const MotionModel& model = motion.model;
  if (!(std::isnan(motion.fps) && std::isnan(model.fps))) {
    MOTIONDB_RETURN_IF_ERROR(Reconcile(motion.fps, model.fps, what + ": fps", &out->fps));
  } else {
    out->fps = motion.fps;
  }
  MOTIONDB_RETURN_IF_ERROR(
      Reconcile(motion.frames, model.frames, what + ": frame count", &out->frames));
  out->points =
      model.points != 0 ? model.points : static_cast<int>(motion.point_names.size());
  out->created = motion.created_unix != 0 ? motion.created_unix
                                          : static_cast<int64_t>(std::time(nullptr));
  return Status::OK();
}

// AlreadyExists when `hash` is stored as either kind of content hash.
Status CheckHashFree(sqlite3* db, const std::string& hash, const std::string& what) {
  if (hash.empty()) return Status::OK();
  Stmt st(db);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "SELECT name FROM motions WHERE content_hash = ?1 OR legacy_hash = ?1", what));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(1, hash));
  bool row = false;
  MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
  if (row) {
    return Status::AlreadyExists("content already stored as motion '" + st.Text(0) + "'");
  }
  return Status::OK();
}

// AlreadyExists when the name or either hash of `motion` is taken.
Status CheckMotionFree(sqlite3* db, const StoredMotion& motion, const std::string& what) {
  {
    Stmt st(db);
    MOTIONDB_RETURN_IF_ERROR(st.Prepare("SELECT 1 FROM motions WHERE name = ?", what));
    MOTIONDB_RETURN_IF_ERROR(st.BindText(1, motion.name));
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    if (row) return Status::AlreadyExists("motion '" + motion.name + "' already exists");
  }
  MOTIONDB_RETURN_IF_ERROR(CheckHashFree(db, motion.content_hash, what));
  return CheckHashFree(db, motion.legacy_hash, what);
}

// Inserts the motions row (`source` already encoded) and sets *id.
Status InsertMotionRow(sqlite3* db, const StoredMotion& motion, const MotionRowScalars& sc,
                       const std::string& source, const std::string& what, int64_t* id) {
  const MotionModel& model = motion.model;
  Stmt st(db);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "INSERT INTO motions (name, label, source_file, source_format, "
      "content_hash, fps, frames, points, point_names, point_parts, "
      "fit_settings, relative_error, mpjpe_mm, fit_seconds, created, "
      "blend_frames, segmentation, source, features, features_version, legacy_hash, "
      "point_parents) "
      "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
      what));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(1, motion.name));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(2, motion.label));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(3, motion.source_file));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(4, motion.source_format));
  MOTIONDB_RETURN_IF_ERROR(st.BindTextOrNull(5, motion.content_hash));
  MOTIONDB_RETURN_IF_ERROR(st.BindDouble(6, sc.fps));
  MOTIONDB_RETURN_IF_ERROR(st.BindInt(7, sc.frames));
  MOTIONDB_RETURN_IF_ERROR(st.BindInt(8, sc.points));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(9, EncodeNames(motion.point_names)));
  MOTIONDB_RETURN_IF_ERROR(st.BindBlob(10, EncodeInts(motion.point_parts)));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(11, motion.fit_settings_json));
  MOTIONDB_RETURN_IF_ERROR(st.BindDouble(12, model.relative_error));
  MOTIONDB_RETURN_IF_ERROR(st.BindDouble(13, model.mpjpe_mm));
  MOTIONDB_RETURN_IF_ERROR(st.BindDouble(14, model.fit_seconds));
  MOTIONDB_RETURN_IF_ERROR(st.BindInt(15, sc.created));
  MOTIONDB_RETURN_IF_ERROR(st.BindInt(16, model.blend_frames));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(17, motion.segmentation));
  MOTIONDB_RETURN_IF_ERROR(source.empty() ? st.BindNull(18) : st.BindBlob(18, source));
  const bool whole = !motion.whole_features.empty();
  MOTIONDB_RETURN_IF_ERROR(whole ? st.BindBlob(19, EncodeFloats(motion.whole_features))
                                 : st.BindNull(19));
  MOTIONDB_RETURN_IF_ERROR(st.BindInt(20, whole ? kWindowFeaturesVersion : 0));
  MOTIONDB_RETURN_IF_ERROR(st.BindTextOrNull(21, motion.legacy_hash));
  MOTIONDB_RETURN_IF_ERROR(motion.point_parents.empty()
                               ? st.BindNull(22)
                               : st.BindBlob(22, EncodeInts(motion.point_parents)));
  MOTIONDB_RETURN_IF_ERROR(st.Run());
  *id = sqlite3_last_insert_rowid(db);
  return Status::OK();
}

}  // namespace

Status Catalog::PutMotion(StoredMotion* motion) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = "storing motion '" + motion->name + "'";
  if (motion->name.empty()) {
    return Status::InvalidArgument("storing a motion: the name is empty");
  }
  MOTIONDB_RETURN_IF_ERROR(CheckStoredShape(*motion, what));
  std::string source;
  if (motion->source.size() > 0) {
    Status st = EncodePositions(motion->source, &source);
    if (!st.ok()) return Status::InvalidArgument(what + ": " + st.message());
  }
  MotionRowScalars scalars;
  MOTIONDB_RETURN_IF_ERROR(DeriveScalars(*motion, what, &scalars));

  Transaction txn(db_);
  MOTIONDB_RETURN_IF_ERROR(txn.Begin(what));
  MOTIONDB_RETURN_IF_ERROR(CheckMotionFree(db_, *motion, what));
  int64_t id = 0;
  MOTIONDB_RETURN_IF_ERROR(InsertMotionRow(db_, *motion, scalars, source, what, &id));
  MOTIONDB_RETURN_IF_ERROR(InsertSegments(db_, id, *motion, what));
  MOTIONDB_RETURN_IF_ERROR(InsertWindows(db_, id, motion->window_features, what));
  MOTIONDB_RETURN_IF_ERROR(txn.Commit(what));
  motion->id = id;
  motion->created_unix = scalars.created;
  return Status::OK();
}

Status Catalog::GetMotion(const std::string& name, StoredMotion* motion) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string sql =
      std::string("SELECT ") + kMotionColumns + " FROM motions WHERE name = ?";
  return LoadMotion(
      db_, sql, "motion '" + name + "'",
      [&](Stmt* st) { return st->BindText(1, name); }, motion);
}

Status Catalog::GetMotionById(int64_t id, StoredMotion* motion) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string sql =
      std::string("SELECT ") + kMotionColumns + " FROM motions WHERE id = ?";
  return LoadMotion(
      db_, sql, "motion id " + std::to_string(id),
      [&](Stmt* st) { return st->BindInt(1, id); }, motion);
}

Status Catalog::FindByHash(const std::string& hash, std::string* name) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = "looking up content hash " + hash;
  if (hash.empty()) return Status::NotFound("empty content hash");
  Stmt st(db_);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "SELECT name FROM motions WHERE content_hash = ?1 OR legacy_hash = ?1", what));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(1, hash));
  bool row = false;
  MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
  if (!row) return Status::NotFound("no motion has content hash " + hash);
  *name = st.Text(0);
  return Status::OK();
}

Status Catalog::AdoptContentHash(const std::string& legacy_hash,
                                 const std::string& content_hash) {
  std::lock_guard<std::mutex> lock(mu_);
  if (legacy_hash.empty() || content_hash.empty()) return Status::OK();
  const std::string what = "recording content hash " + content_hash +
                           " for legacy hash " + legacy_hash;
  // A motion already holding content_hash keeps it (UNIQUE): nothing to do.
  Stmt st(db_);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "UPDATE motions SET content_hash = ?1 WHERE legacy_hash = ?2 AND "
      "content_hash IS NULL AND NOT EXISTS "
      "(SELECT 1 FROM motions WHERE content_hash = ?1)",
      what));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(1, content_hash));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(2, legacy_hash));
  return st.Run();
}

Status Catalog::ListMotions(std::vector<MotionSummary>* out) {
  return ListMotions(MotionListPage(), out);
}

Status Catalog::ListMotions(const MotionListPage& page,
                            std::vector<MotionSummary>* out) {
  std::lock_guard<std::mutex> lock(mu_);
  out->clear();
  Stmt st(db_);
  // The first segment (f) joins on the segments' primary key, so a page is
  // still one query.
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "SELECT m.id, m.name, m.label, m.source_file, m.fps, m.frames, m.points, "
      "(SELECT COUNT(*) FROM segments s WHERE s.motion_id = m.id), "
      "m.relative_error, m.mpjpe_mm, m.created, m.segmentation, "
      "m.source IS NOT NULL, m.source_format, "
      "COALESCE(NULLIF(m.content_hash, ''), m.legacy_hash), f.basis_kind, "
      "f.oscillators, f.per_axis, f.sharpness, f.center_kind, f.center_p0 "
      "FROM motions m LEFT JOIN segments f ON f.motion_id = m.id AND f.idx = 0 "
      "WHERE m.name > ?1 AND (?2 = '' OR m.label = ?2) ORDER BY m.name LIMIT ?3",
      "listing motions in " + path_));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(1, page.after_name));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(2, page.label));
  MOTIONDB_RETURN_IF_ERROR(st.BindInt(3, page.limit > 0 ? page.limit : -1));
  for (;;) {
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    if (!row) break;
    MotionSummary s;
    s.id = st.Int(0);
    s.name = st.Text(1);
    s.label = st.Text(2);
    s.source_file = st.Text(3);
    s.fps = st.Double(4);
    s.frames = static_cast<int>(st.Int(5));
    s.points = static_cast<int>(st.Int(6));
    s.segments = static_cast<int>(st.Int(7));
    s.relative_error = st.Double(8);
    s.mpjpe_mm = st.Double(9);
    s.created_unix = st.Int(10);
    s.segmentation = st.Text(11);
    s.has_source = st.Int(12) != 0;
    s.source_format = st.Text(13);
    s.content_hash = st.Text(14);
    if (!st.IsNull(15)) {
      MOTIONDB_RETURN_IF_ERROR(BasisFromColumns(
          st.Int(15), st.Int(16), st.Int(17), st.Double(18), st.Int(19),
          st.Double(20), "motion '" + s.name + "' segment 0", &s.basis));
    }
    out->push_back(std::move(s));
  }
  return Status::OK();
}

Status Catalog::DeleteMotion(const std::string& name, int64_t* id) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = "deleting motion '" + name + "'";
  Transaction txn(db_);
  MOTIONDB_RETURN_IF_ERROR(txn.Begin(what));
  int64_t found = 0;
  {
    Stmt st(db_);
    MOTIONDB_RETURN_IF_ERROR(st.Prepare("SELECT id FROM motions WHERE name = ?", what));
    MOTIONDB_RETURN_IF_ERROR(st.BindText(1, name));
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    if (!row) return Status::NotFound("motion '" + name + "' not found");
    found = st.Int(0);
  }
  {
    // Segments and windows go with it (ON DELETE CASCADE).
    Stmt st(db_);
    MOTIONDB_RETURN_IF_ERROR(st.Prepare("DELETE FROM motions WHERE id = ?", what));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(1, found));
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }
  MOTIONDB_RETURN_IF_ERROR(txn.Commit(what));
  *id = found;
  return Status::OK();
}

namespace {

// Counts, page size and integrity_check of `db` in one read transaction (one
// snapshot); db_bytes without the WAL.
Status ReadStats(sqlite3* db, const std::string& path, CatalogStats* stats) {
  *stats = CatalogStats();
  const std::string what = "reading stats of " + path;
  MOTIONDB_RETURN_IF_ERROR(Exec(db, "BEGIN", what + ": starting a transaction"));
  // Ends the read transaction on every path (nothing to roll back).
  struct EndRead {
    sqlite3* db;
    ~EndRead() { sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr); }
  } end_read{db};
  MOTIONDB_RETURN_IF_ERROR(
      QueryInt(db, "SELECT COUNT(*) FROM motions", &stats->motions));
  MOTIONDB_RETURN_IF_ERROR(
      QueryInt(db, "SELECT COUNT(*) FROM segments", &stats->segments));
  int64_t page_count = 0, page_size = 0, version = 0;
  MOTIONDB_RETURN_IF_ERROR(QueryInt(db, "PRAGMA page_count", &page_count));
  MOTIONDB_RETURN_IF_ERROR(QueryInt(db, "PRAGMA page_size", &page_size));
  MOTIONDB_RETURN_IF_ERROR(QueryInt(db, "PRAGMA user_version", &version));
  stats->db_bytes = page_count * page_size;
  stats->schema_version = static_cast<int>(version);
  Stmt st(db);
  MOTIONDB_RETURN_IF_ERROR(
      st.Prepare("PRAGMA integrity_check", "checking integrity of " + path));
  for (;;) {
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    if (!row) break;
    if (!stats->integrity.empty()) stats->integrity += '\n';
    stats->integrity += st.Text(0);
  }
  return Status::OK();
}

}  // namespace

Status Catalog::Stats(CatalogStats* stats) {
  if (path_ == ":memory:" || path_.empty()) {
    // A private database: no other connection can see it.
    std::lock_guard<std::mutex> lock(mu_);
    return ReadStats(db_, path_, stats);
  }
  // integrity_check reads every page (minutes on a big database), so it
  // runs on a connection of its own, without mu_: under WAL a reader sees
  // one snapshot and neither blocks nor is blocked by writers.
  sqlite3* db = nullptr;
  int rc = sqlite3_open_v2(path_.c_str(), &db,
                           SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    Status st = FromSqlite(db, rc, "opening " + path_ + " to check it");
    sqlite3_close_v2(db);
    return st;
  }
  sqlite3_extended_result_codes(db, 1);
  sqlite3_busy_timeout(db, 5000);  // a checkpoint or recovery in progress
  Status st = ReadStats(db, path_, stats);
  sqlite3_close_v2(db);
  MOTIONDB_RETURN_IF_ERROR(st);
  std::error_code ec;
  const auto wal = std::filesystem::file_size(path_ + "-wal", ec);
  if (!ec) stats->db_bytes += static_cast<int64_t>(wal);
  return Status::OK();
}

}  // namespace motiondb
