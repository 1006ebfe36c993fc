// Catalog over the SQLite3 C API.
//
// Durability: WAL journal with synchronous=FULL. Under WAL, NORMAL never
// corrupts the database but may lose the last commits on power loss; FULL
// syncs the WAL on every commit, so a PutMotion that returned OK survives
// a power cut. One fsync per motion is negligible next to fitting it
// (seconds), so we take the stronger guarantee.
//
// Encodings (all exact, independent of the host byte order):
//   point_names  TEXT, a JSON array of strings (any byte survives: '"', '\'
//                and control characters are escaped, other bytes are kept);
//   point_parts  BLOB, int32 little-endian per point;
//   frequencies  BLOB, float64 little-endian per oscillator;
//   weights      BLOB, int32 rows, int32 cols, then rows*cols float64 in
//                column-major (Eigen) order, all little-endian;
//   features     BLOB, float32 little-endian per dimension.
// REAL columns store NaN as NULL (SQLite has no NaN) and read NULL as NaN.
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

#include "core/features.h"
#include "index/blob_codec.h"
#include "index/catalog_schema.h"
#include "index/sqlite_util.h"

namespace motiondb {
namespace {

// One of two values that must agree; 0 means "not set".
template <typename T>
Status Reconcile(T a, T b, const std::string& what, T* out) {
  if (a != 0 && b != 0 && a != b) {
    return Status::InvalidArgument(what + " differs: " + std::to_string(a) +
                                   " in the motion, " + std::to_string(b) +
                                   " in its model");
  }
  *out = a != 0 ? a : b;
  return Status::OK();
}

constexpr const char* kMotionColumns =
    "id, name, label, source_file, source_format, content_hash, fps, frames, "
    "points, point_names, point_parts, fit_settings, relative_error, "
    "mpjpe_mm, fit_seconds, created, blend_frames";

Status ReadMotionRow(const Stmt& st, StoredMotion* m) {
  *m = StoredMotion();
  m->id = st.Int(0);
  m->name = st.Text(1);
  m->label = st.Text(2);
  m->source_file = st.Text(3);
  m->source_format = st.Text(4);
  m->content_hash = st.Text(5);
  m->fps = st.Double(6);
  m->frames = static_cast<int>(st.Int(7));
  m->model.fps = m->fps;
  m->model.frames = m->frames;
  m->model.points = static_cast<int>(st.Int(8));
  const std::string what = "motion '" + m->name + "'";
  MOTIONDB_RETURN_IF_ERROR(
      DecodeNames(st.Text(9), what + " point_names", &m->point_names));
  MOTIONDB_RETURN_IF_ERROR(
      DecodeInts(st.Blob(10), what + " point_parts", &m->point_parts));
  if (!m->point_parts.empty() && m->point_parts.size() != m->point_names.size()) {
    return Status::Corruption(what + " has " +
                              std::to_string(m->point_parts.size()) +
                              " point parts for " +
                              std::to_string(m->point_names.size()) +
                              " point names");
  }
  m->fit_settings_json = st.Text(11);
  m->model.relative_error = st.Double(12);
  m->model.mpjpe_mm = st.Double(13);
  m->model.fit_seconds = st.Double(14);
  m->created_unix = st.Int(15);
  m->model.blend_frames = static_cast<int>(st.Int(16));
  return Status::OK();
}

Status LoadSegments(sqlite3* db, StoredMotion* m) {
  const std::string what = "motion '" + m->name + "'";
  Stmt st(db);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "SELECT idx, start, \"end\", frequencies, basis_kind, oscillators, "
      "per_axis, sharpness, weights, features, relative_error, rmse_mm, "
      "mpjpe_mm, COALESCE(origin, start) FROM segments WHERE motion_id = ? "
      "ORDER BY idx",
      "reading the segments of " + what));
  MOTIONDB_RETURN_IF_ERROR(st.BindInt(1, m->id));
  for (;;) {
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    if (!row) break;
    const int64_t idx = st.Int(0);
    const std::string seg = what + " segment " + std::to_string(idx);
    if (idx != static_cast<int64_t>(m->model.segments.size())) {
      return Status::Corruption(what + " has segment " + std::to_string(idx) +
                                " where segment " +
                                std::to_string(m->model.segments.size()) +
                                " was expected");
    }
    SegmentModel s;
    s.start = static_cast<int>(st.Int(1));
    s.end = static_cast<int>(st.Int(2));
    s.origin = static_cast<int>(st.Int(13));
    MOTIONDB_RETURN_IF_ERROR(
        DecodeDoubles(st.Blob(3), seg + " frequencies", &s.frequencies_hz));
    const int64_t kind = st.Int(4);
    if (kind < 0 || kind > static_cast<int>(BasisKind::kPolynomial)) {
      return Status::Corruption(seg + " has unknown basis kind " +
                                std::to_string(kind));
    }
    s.basis.kind = static_cast<BasisKind>(kind);
    s.basis.oscillators = static_cast<int>(st.Int(5));
    s.basis.per_axis = static_cast<int>(st.Int(6));
    s.basis.sharpness = st.Double(7);
    MOTIONDB_RETURN_IF_ERROR(DecodeMatrix(st.Blob(8), seg + " weights", &s.weights));
    std::vector<float> features;
    MOTIONDB_RETURN_IF_ERROR(DecodeFloats(st.Blob(9), seg + " features", &features));
    if (features.size() != static_cast<size_t>(kFeatureDims)) {
      return Status::Corruption(seg + " features blob has " +
                                std::to_string(features.size() * 4) +
                                " bytes, expected " +
                                std::to_string(kFeatureDims * 4));
    }
    s.relative_error = st.Double(10);
    s.rmse_mm = st.Double(11);
    s.mpjpe_mm = st.Double(12);
    m->model.segments.push_back(std::move(s));
    m->segment_features.push_back(std::move(features));
  }
  return Status::OK();
}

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

Status Catalog::PutMotion(StoredMotion* motion) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = "storing motion '" + motion->name + "'";
  if (motion->name.empty()) {
    return Status::InvalidArgument("storing a motion: the name is empty");
  }
  const MotionModel& model = motion->model;
  if (!motion->point_parts.empty() &&
      motion->point_parts.size() != motion->point_names.size()) {
    return Status::InvalidArgument(
        what + ": " + std::to_string(motion->point_parts.size()) +
        " point parts for " + std::to_string(motion->point_names.size()) +
        " point names");
  }
  if (motion->segment_features.size() != model.segments.size()) {
    return Status::InvalidArgument(
        what + ": " + std::to_string(motion->segment_features.size()) +
        " feature vectors for " + std::to_string(model.segments.size()) +
        " segments");
  }
  for (size_t i = 0; i < model.segments.size(); ++i) {
    if (motion->segment_features[i].size() != static_cast<size_t>(kFeatureDims)) {
      return Status::InvalidArgument(
          what + ": segment " + std::to_string(i) + " has " +
          std::to_string(motion->segment_features[i].size()) +
          " features, expected " + std::to_string(kFeatureDims));
    }
    const Eigen::MatrixXd& w = model.segments[i].weights;
    if (w.rows() > std::numeric_limits<int32_t>::max() ||
        w.cols() > std::numeric_limits<int32_t>::max()) {
      return Status::InvalidArgument(what + ": segment " + std::to_string(i) +
                                     " weights are too large");
    }
  }
  double fps = 0;
  int frames = 0;
  if (!(std::isnan(motion->fps) && std::isnan(model.fps))) {
    MOTIONDB_RETURN_IF_ERROR(Reconcile(motion->fps, model.fps, what + ": fps", &fps));
  } else {
    fps = motion->fps;
  }
  MOTIONDB_RETURN_IF_ERROR(
      Reconcile(motion->frames, model.frames, what + ": frame count", &frames));
  const int points =
      model.points != 0 ? model.points : static_cast<int>(motion->point_names.size());
  const int64_t created =
      motion->created_unix != 0 ? motion->created_unix
                                : static_cast<int64_t>(std::time(nullptr));

  Transaction txn(db_);
  MOTIONDB_RETURN_IF_ERROR(txn.Begin(what));
  {
    Stmt st(db_);
    MOTIONDB_RETURN_IF_ERROR(
        st.Prepare("SELECT 1 FROM motions WHERE name = ?", what));
    MOTIONDB_RETURN_IF_ERROR(st.BindText(1, motion->name));
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    if (row) {
      return Status::AlreadyExists("motion '" + motion->name +
                                   "' already exists");
    }
  }
  if (!motion->content_hash.empty()) {
    Stmt st(db_);
    MOTIONDB_RETURN_IF_ERROR(
        st.Prepare("SELECT name FROM motions WHERE content_hash = ?", what));
    MOTIONDB_RETURN_IF_ERROR(st.BindText(1, motion->content_hash));
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    if (row) {
      return Status::AlreadyExists("content already stored as motion '" +
                                   st.Text(0) + "'");
    }
  }
  int64_t id = 0;
  {
    Stmt st(db_);
    MOTIONDB_RETURN_IF_ERROR(st.Prepare(
        "INSERT INTO motions (name, label, source_file, source_format, "
        "content_hash, fps, frames, points, point_names, point_parts, "
        "fit_settings, relative_error, mpjpe_mm, fit_seconds, created, "
        "blend_frames) "
        "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        what));
    MOTIONDB_RETURN_IF_ERROR(st.BindText(1, motion->name));
    MOTIONDB_RETURN_IF_ERROR(st.BindText(2, motion->label));
    MOTIONDB_RETURN_IF_ERROR(st.BindText(3, motion->source_file));
    MOTIONDB_RETURN_IF_ERROR(st.BindText(4, motion->source_format));
    MOTIONDB_RETURN_IF_ERROR(st.BindTextOrNull(5, motion->content_hash));
    MOTIONDB_RETURN_IF_ERROR(st.BindDouble(6, fps));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(7, frames));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(8, points));
    MOTIONDB_RETURN_IF_ERROR(st.BindText(9, EncodeNames(motion->point_names)));
    MOTIONDB_RETURN_IF_ERROR(st.BindBlob(10, EncodeInts(motion->point_parts)));
    MOTIONDB_RETURN_IF_ERROR(st.BindText(11, motion->fit_settings_json));
    MOTIONDB_RETURN_IF_ERROR(st.BindDouble(12, model.relative_error));
    MOTIONDB_RETURN_IF_ERROR(st.BindDouble(13, model.mpjpe_mm));
    MOTIONDB_RETURN_IF_ERROR(st.BindDouble(14, model.fit_seconds));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(15, created));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(16, model.blend_frames));
    MOTIONDB_RETURN_IF_ERROR(st.Run());
    id = sqlite3_last_insert_rowid(db_);
  }
  {
    Stmt st(db_);
    MOTIONDB_RETURN_IF_ERROR(st.Prepare(
        "INSERT INTO segments (motion_id, idx, start, \"end\", frequencies, "
        "basis_kind, oscillators, per_axis, sharpness, weights, features, "
        "relative_error, rmse_mm, mpjpe_mm, origin, features_version) "
        "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        what + ": inserting segments"));
    for (size_t i = 0; i < model.segments.size(); ++i) {
      const SegmentModel& s = model.segments[i];
      MOTIONDB_RETURN_IF_ERROR(st.BindInt(1, id));
      MOTIONDB_RETURN_IF_ERROR(st.BindInt(2, static_cast<int64_t>(i)));
      MOTIONDB_RETURN_IF_ERROR(st.BindInt(3, s.start));
      MOTIONDB_RETURN_IF_ERROR(st.BindInt(4, s.end));
      MOTIONDB_RETURN_IF_ERROR(st.BindBlob(5, EncodeDoubles(s.frequencies_hz)));
      MOTIONDB_RETURN_IF_ERROR(st.BindInt(6, static_cast<int>(s.basis.kind)));
      MOTIONDB_RETURN_IF_ERROR(st.BindInt(7, s.basis.oscillators));
      MOTIONDB_RETURN_IF_ERROR(st.BindInt(8, s.basis.per_axis));
      MOTIONDB_RETURN_IF_ERROR(st.BindDouble(9, s.basis.sharpness));
      MOTIONDB_RETURN_IF_ERROR(st.BindBlob(10, EncodeMatrix(s.weights)));
      MOTIONDB_RETURN_IF_ERROR(st.BindBlob(11, EncodeFloats(motion->segment_features[i])));
      MOTIONDB_RETURN_IF_ERROR(st.BindDouble(12, s.relative_error));
      MOTIONDB_RETURN_IF_ERROR(st.BindDouble(13, s.rmse_mm));
      MOTIONDB_RETURN_IF_ERROR(st.BindDouble(14, s.mpjpe_mm));
      MOTIONDB_RETURN_IF_ERROR(st.BindInt(15, s.origin));
      MOTIONDB_RETURN_IF_ERROR(st.BindInt(16, kFeaturesVersion));
      MOTIONDB_RETURN_IF_ERROR(st.Run());
      MOTIONDB_RETURN_IF_ERROR(st.Reset());
    }
  }
  MOTIONDB_RETURN_IF_ERROR(txn.Commit(what));
  motion->id = id;
  motion->created_unix = created;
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

Status Catalog::FindByHash(const std::string& content_hash, std::string* name) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = "looking up content hash " + content_hash;
  if (content_hash.empty()) return Status::NotFound("empty content hash");
  Stmt st(db_);
  MOTIONDB_RETURN_IF_ERROR(
      st.Prepare("SELECT name FROM motions WHERE content_hash = ?", what));
  MOTIONDB_RETURN_IF_ERROR(st.BindText(1, content_hash));
  bool row = false;
  MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
  if (!row) return Status::NotFound("no motion has content hash " + content_hash);
  *name = st.Text(0);
  return Status::OK();
}

Status Catalog::ListMotions(std::vector<MotionSummary>* out) {
  std::lock_guard<std::mutex> lock(mu_);
  out->clear();
  Stmt st(db_);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "SELECT m.id, m.name, m.label, m.source_file, m.fps, m.frames, m.points, "
      "(SELECT COUNT(*) FROM segments s WHERE s.motion_id = m.id), "
      "m.relative_error, m.mpjpe_mm, m.created FROM motions m ORDER BY m.name",
      "listing motions in " + path_));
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
    // Segments go with it (ON DELETE CASCADE).
    Stmt st(db_);
    MOTIONDB_RETURN_IF_ERROR(st.Prepare("DELETE FROM motions WHERE id = ?", what));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(1, found));
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }
  MOTIONDB_RETURN_IF_ERROR(txn.Commit(what));
  *id = found;
  return Status::OK();
}

Status Catalog::ForEachSegmentFeatures(
    const std::function<void(int64_t, int, const std::vector<float>&)>& fn) {
  std::lock_guard<std::mutex> lock(mu_);
  Stmt st(db_);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "SELECT motion_id, idx, features FROM segments ORDER BY motion_id, idx",
      "reading segment features from " + path_));
  std::vector<float> features;
  for (;;) {
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    if (!row) break;
    const int64_t motion_id = st.Int(0);
    const int idx = static_cast<int>(st.Int(1));
    const std::string what = "motion id " + std::to_string(motion_id) +
                             " segment " + std::to_string(idx) + " features";
    MOTIONDB_RETURN_IF_ERROR(DecodeFloats(st.Blob(2), what, &features));
    if (features.size() != static_cast<size_t>(kFeatureDims)) {
      return Status::Corruption(what + " blob has " +
                                std::to_string(features.size() * 4) +
                                " bytes, expected " +
                                std::to_string(kFeatureDims * 4));
    }
    fn(motion_id, idx, features);
  }
  return Status::OK();
}

Status Catalog::ListStaleFeatures(std::vector<int64_t>* motion_ids) {
  std::lock_guard<std::mutex> lock(mu_);
  motion_ids->clear();
  Stmt st(db_);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "SELECT DISTINCT motion_id FROM segments WHERE features_version != ? "
      "ORDER BY motion_id",
      "listing stale segment features in " + path_));
  MOTIONDB_RETURN_IF_ERROR(st.BindInt(1, kFeaturesVersion));
  for (;;) {
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    if (!row) break;
    motion_ids->push_back(st.Int(0));
  }
  return Status::OK();
}

Status Catalog::ReplaceSegmentFeatures(
    int64_t motion_id, const std::vector<std::vector<float>>& features) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = "replacing features of motion id " +
                           std::to_string(motion_id) + " in " + path_;
  for (const std::vector<float>& f : features)
    if (f.size() != static_cast<size_t>(kFeatureDims))
      return Status::InvalidArgument(what + ": a vector has " +
                                     std::to_string(f.size()) +
                                     " values, expected " +
                                     std::to_string(kFeatureDims));
  Transaction txn(db_);
  MOTIONDB_RETURN_IF_ERROR(txn.Begin(what));
  int64_t segments = 0;
  {
    Stmt st(db_);
    MOTIONDB_RETURN_IF_ERROR(
        st.Prepare("SELECT COUNT(*) FROM segments WHERE motion_id = ?", what));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(1, motion_id));
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    if (row) segments = st.Int(0);
  }
  if (segments == 0) return Status::NotFound(what + ": no such motion");
  if (segments != static_cast<int64_t>(features.size()))
    return Status::InvalidArgument(what + ": " + std::to_string(features.size()) +
                                   " vectors for " + std::to_string(segments) +
                                   " segments");
  Stmt st(db_);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "UPDATE segments SET features = ?, features_version = ? "
      "WHERE motion_id = ? AND idx = ?",
      what));
  for (size_t i = 0; i < features.size(); ++i) {
    MOTIONDB_RETURN_IF_ERROR(st.BindBlob(1, EncodeFloats(features[i])));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(2, kFeaturesVersion));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(3, motion_id));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(4, static_cast<int64_t>(i)));
    MOTIONDB_RETURN_IF_ERROR(st.Run());
    MOTIONDB_RETURN_IF_ERROR(st.Reset());
  }
  return txn.Commit(what);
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
