// Catalog calls that read or rewrite what queries run on: the feature
// vectors behind the index, re-segmented models and the kept recordings.
#include <sqlite3.h>

#include <string>
#include <utility>
#include <vector>

#include "core/features/features.h"
#include "core/features/window_features.h"
#include "index/blob_codec.h"
#include "index/catalog.h"
#include "index/catalog_rows.h"
#include "index/sqlite_util.h"

namespace motiondb {

namespace {

Status CheckVector(const std::vector<float>& v, const std::string& what) {
  if (v.size() != static_cast<size_t>(kFeatureDims))
    return Status::Corruption(what + " blob has " + std::to_string(v.size() * 4) +
                              " bytes, expected " + std::to_string(kFeatureDims * 4));
  return Status::OK();
}

// Every motion's index entry without its segments and windows, by id.
Status ReadIndexMotions(sqlite3* db, std::vector<MotionIndexEntry>* out) {
  Stmt st(db);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "SELECT id, name, label, fps, frames, features FROM motions ORDER BY id",
      "reading the motions to index"));
  for (;;) {
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    if (!row) break;
    MotionIndexEntry e;
    e.id = st.Int(0);
    e.name = st.Text(1);
    e.label = st.Text(2);
    e.fps = st.Double(3);
    e.frames = static_cast<int>(st.Int(4));
    if (!st.IsNull(5)) {
      const std::string what = "motion '" + e.name + "' features";
      MOTIONDB_RETURN_IF_ERROR(DecodeFloats(st.Blob(5), what, &e.whole_features));
      MOTIONDB_RETURN_IF_ERROR(CheckVector(e.whole_features, what));
    }
    out->push_back(std::move(e));
  }
  return Status::OK();
}

// Adds the segment and window rows to `entries` (both in id order).
Status ReadIndexRows(sqlite3* db, std::vector<MotionIndexEntry>* entries) {
  Stmt seg(db);
  MOTIONDB_RETURN_IF_ERROR(seg.Prepare(kIndexRowsSql, "reading segment features"));
  size_t at = 0;
  for (bool row = true;;) {
    MOTIONDB_RETURN_IF_ERROR(seg.Step(&row));
    if (!row) break;
    const int64_t id = seg.Int(0);
    while (at < entries->size() && (*entries)[at].id < id) ++at;
    if (at == entries->size() || (*entries)[at].id != id) continue;  // orphan row
    MotionIndexEntry& e = (*entries)[at];
    const std::string what = "motion '" + e.name + "' segment " + std::to_string(seg.Int(1));
    if (seg.Int(1) != static_cast<int64_t>(e.segment_starts.size()))
      return Status::Corruption(what + " is out of order");
    std::vector<float> f;
    MOTIONDB_RETURN_IF_ERROR(DecodeFloats(seg.Blob(3), what + " features", &f));
    MOTIONDB_RETURN_IF_ERROR(CheckVector(f, what + " features"));
    e.segment_starts.push_back(static_cast<int>(seg.Int(2)));
    e.segment_features.push_back(std::move(f));
  }
  Stmt win(db);
  MOTIONDB_RETURN_IF_ERROR(win.Prepare(
      "SELECT motion_id, scale, features FROM windows ORDER BY motion_id, scale",
      "reading window features"));
  at = 0;
  for (bool row = true;;) {
    MOTIONDB_RETURN_IF_ERROR(win.Step(&row));
    if (!row) break;
    const int64_t id = win.Int(0);
    while (at < entries->size() && (*entries)[at].id < id) ++at;
    if (at == entries->size() || (*entries)[at].id != id) continue;
    MotionIndexEntry& e = (*entries)[at];
    const int64_t scale = win.Int(1);
    const std::string what = "motion '" + e.name + "' windows of scale " + std::to_string(scale);
    if (scale < 0 || scale >= kWindowScales) return Status::Corruption(what + ": unknown scale");
    std::vector<float>& f = e.window_features[scale];
    MOTIONDB_RETURN_IF_ERROR(DecodeFloats(win.Blob(2), what, &f));
    const size_t expected =
        WindowSpans(e.frames, e.fps, static_cast<int>(scale)).size() * kFeatureDims;
    if (f.size() != expected)
      return Status::Corruption(what + " hold " + std::to_string(f.size()) +
                                " values, expected " + std::to_string(expected));
  }
  return Status::OK();
}

}  // namespace

Status Catalog::GetSource(int64_t id, Eigen::MatrixXd* positions) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = "motion id " + std::to_string(id) + " source";
  Stmt st(db_);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare("SELECT name, source FROM motions WHERE id = ?",
                                      "reading the " + what));
  MOTIONDB_RETURN_IF_ERROR(st.BindInt(1, id));
  bool row = false;
  MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
  if (!row) return Status::NotFound("motion id " + std::to_string(id) + " not found");
  if (st.IsNull(1))
    return Status::NotFound("motion '" + st.Text(0) + "' has no kept recording");
  return DecodePositions(st.Blob(1), "motion '" + st.Text(0) + "' source", positions);
}

Status Catalog::ReplaceModel(const StoredMotion& m) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = "replacing the model of motion '" + m.name + "'";
  MOTIONDB_RETURN_IF_ERROR(CheckStoredShape(m, what));
  if (m.whole_features.empty())
    return Status::InvalidArgument(what + ": the whole motion's features are missing");
  Transaction txn(db_);
  MOTIONDB_RETURN_IF_ERROR(txn.Begin(what));
  {
    Stmt st(db_);
    MOTIONDB_RETURN_IF_ERROR(st.Prepare(
        "UPDATE motions SET fit_settings = ?, relative_error = ?, mpjpe_mm = ?, "
        "fit_seconds = ?, blend_frames = ?, segmentation = ?, features = ?, "
        "features_version = ? WHERE id = ? AND frames = ?",
        what));
    MOTIONDB_RETURN_IF_ERROR(st.BindText(1, m.fit_settings_json));
    MOTIONDB_RETURN_IF_ERROR(st.BindDouble(2, m.model.relative_error));
    MOTIONDB_RETURN_IF_ERROR(st.BindDouble(3, m.model.mpjpe_mm));
    MOTIONDB_RETURN_IF_ERROR(st.BindDouble(4, m.model.fit_seconds));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(5, m.model.blend_frames));
    MOTIONDB_RETURN_IF_ERROR(st.BindText(6, m.segmentation));
    MOTIONDB_RETURN_IF_ERROR(st.BindBlob(7, EncodeFloats(m.whole_features)));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(8, kWindowFeaturesVersion));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(9, m.id));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(10, m.model.frames));
    MOTIONDB_RETURN_IF_ERROR(st.Run());
    if (sqlite3_changes(db_) != 1)
      return Status::NotFound(what + ": no motion id " + std::to_string(m.id) + " with " +
                              std::to_string(m.model.frames) + " frames");
  }
  MOTIONDB_RETURN_IF_ERROR(DeleteSegmentsAndWindows(db_, m.id, what));
  MOTIONDB_RETURN_IF_ERROR(InsertSegments(db_, m.id, m, what));
  MOTIONDB_RETURN_IF_ERROR(InsertWindows(db_, m.id, m.window_features, what));
  return txn.Commit(what);
}

Status Catalog::ReadMotionIndex(std::vector<MotionIndexEntry>* entries) {
  std::lock_guard<std::mutex> lock(mu_);
  entries->clear();
  MOTIONDB_RETURN_IF_ERROR(ReadIndexMotions(db_, entries));
  return ReadIndexRows(db_, entries);
}

Status Catalog::ForEachMotionIndex(const std::function<void(const MotionIndexEntry&)>& fn) {
  std::vector<MotionIndexEntry> entries;
  MOTIONDB_RETURN_IF_ERROR(ReadMotionIndex(&entries));
  for (const MotionIndexEntry& e : entries) fn(e);
  return Status::OK();
}

Status Catalog::ListStaleFeatures(std::vector<int64_t>* motion_ids) {
  std::lock_guard<std::mutex> lock(mu_);
  motion_ids->clear();
  Stmt st(db_);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(kStaleFeaturesSql, "listing stale features in " + path_));
  MOTIONDB_RETURN_IF_ERROR(st.BindInt(1, kWindowFeaturesVersion));
  MOTIONDB_RETURN_IF_ERROR(st.BindInt(2, kFeaturesVersion));
  for (;;) {
    bool row = false;
    MOTIONDB_RETURN_IF_ERROR(st.Step(&row));
    if (!row) break;
    motion_ids->push_back(st.Int(0));
  }
  return Status::OK();
}

Status Catalog::ReplaceFeatures(int64_t motion_id,
                                const std::vector<std::vector<float>>& segments,
                                const std::vector<float>& whole,
                                const std::array<std::vector<float>, kWindowScales>& windows) {
  StoredMotion m;
  MOTIONDB_RETURN_IF_ERROR(GetMotionById(motion_id, &m));
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = "replacing the features of motion '" + m.name + "'";
  m.segment_features = segments;
  m.whole_features = whole;
  m.window_features = windows;
  MOTIONDB_RETURN_IF_ERROR(CheckStoredShape(m, what));
  if (whole.size() != static_cast<size_t>(kFeatureDims))
    return Status::InvalidArgument(what + ": the whole motion has " +
                                   std::to_string(whole.size()) + " features");
  Transaction txn(db_);
  MOTIONDB_RETURN_IF_ERROR(txn.Begin(what));
  Stmt st(db_);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "UPDATE segments SET features = ?, features_version = ? WHERE motion_id = ? AND idx = ?",
      what));
  for (size_t i = 0; i < segments.size(); ++i) {
    MOTIONDB_RETURN_IF_ERROR(st.BindBlob(1, EncodeFloats(segments[i])));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(2, kFeaturesVersion));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(3, motion_id));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(4, static_cast<int64_t>(i)));
    MOTIONDB_RETURN_IF_ERROR(st.Run());
    MOTIONDB_RETURN_IF_ERROR(st.Reset());
  }
  Stmt motion(db_);
  MOTIONDB_RETURN_IF_ERROR(motion.Prepare(
      "UPDATE motions SET features = ?, features_version = ? WHERE id = ?", what));
  MOTIONDB_RETURN_IF_ERROR(motion.BindBlob(1, EncodeFloats(whole)));
  MOTIONDB_RETURN_IF_ERROR(motion.BindInt(2, kWindowFeaturesVersion));
  MOTIONDB_RETURN_IF_ERROR(motion.BindInt(3, motion_id));
  MOTIONDB_RETURN_IF_ERROR(motion.Run());
  Stmt drop(db_);
  MOTIONDB_RETURN_IF_ERROR(drop.Prepare("DELETE FROM windows WHERE motion_id = ?", what));
  MOTIONDB_RETURN_IF_ERROR(drop.BindInt(1, motion_id));
  MOTIONDB_RETURN_IF_ERROR(drop.Run());
  MOTIONDB_RETURN_IF_ERROR(InsertWindows(db_, motion_id, windows, what));
  return txn.Commit(what);
}

}  // namespace motiondb
