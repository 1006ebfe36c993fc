#include "index/catalog_rows.h"

#include <limits>
#include <string>
#include <vector>

#include "core/features/features.h"
#include "core/features/window_features.h"
#include "index/blob_codec.h"

namespace motiondb {

Status BasisFromColumns(int64_t kind, int64_t oscillators, int64_t per_axis,
                        double sharpness, int64_t centers, double center_p0,
                        const std::string& what, BasisSpec* basis) {
  if (kind < 0 || kind > static_cast<int>(BasisKind::kPolynomial)) {
    return Status::Corruption(what + " has unknown basis kind " + std::to_string(kind));
  }
  if (centers < 0 || centers > static_cast<int>(CenterKind::kPendulum)) {
    return Status::Corruption(what + " has unknown center kind " + std::to_string(centers));
  }
  basis->kind = static_cast<BasisKind>(kind);
  basis->oscillators = static_cast<int>(oscillators);
  basis->per_axis = static_cast<int>(per_axis);
  basis->sharpness = sharpness;
  basis->centers = static_cast<CenterKind>(centers);
  basis->center_p0 = center_p0;
  return Status::OK();
}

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
  if (!st.IsNull(21)) {
    MOTIONDB_RETURN_IF_ERROR(
        DecodeInts(st.Blob(21), what + " point_parents", &m->point_parents));
  }
  if (!m->point_parents.empty() && m->point_parents.size() != m->point_names.size()) {
    return Status::Corruption(what + " has " + std::to_string(m->point_parents.size()) +
                              " point parents for " + std::to_string(m->point_names.size()) +
                              " point names");
  }
  m->fit_settings_json = st.Text(11);
  m->model.relative_error = st.Double(12);
  m->model.mpjpe_mm = st.Double(13);
  m->model.fit_seconds = st.Double(14);
  m->created_unix = st.Int(15);
  m->model.blend_frames = static_cast<int>(st.Int(16));
  m->segmentation = st.Text(17);
  m->has_source = st.Int(18) != 0;
  m->legacy_hash = st.Text(20);
  if (!st.IsNull(19)) {
    MOTIONDB_RETURN_IF_ERROR(DecodeFloats(st.Blob(19), what + " features", &m->whole_features));
    if (m->whole_features.size() != static_cast<size_t>(kFeatureDims))
      return Status::Corruption(what + " features blob has " +
                                std::to_string(4 * m->whole_features.size()) +
                                " bytes, expected " + std::to_string(4 * kFeatureDims));
  }
  return Status::OK();
}

Status LoadSegments(sqlite3* db, StoredMotion* m) {
  const std::string what = "motion '" + m->name + "'";
  Stmt st(db);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "SELECT idx, start, \"end\", frequencies, basis_kind, oscillators, "
      "per_axis, sharpness, weights, features, relative_error, rmse_mm, "
      "mpjpe_mm, COALESCE(origin, start), features_version, center_kind, "
      "center_p0 FROM segments "
      "WHERE motion_id = ? "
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
    MOTIONDB_RETURN_IF_ERROR(BasisFromColumns(st.Int(4), st.Int(5), st.Int(6),
                                              st.Double(7), st.Int(15),
                                              st.Double(16), seg, &s.basis));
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
    if (st.Int(14) != kFeaturesVersion) m->segment_features_current = false;
    m->model.segments.push_back(std::move(s));
    m->segment_features.push_back(std::move(features));
  }
  return Status::OK();
}

Status CheckStoredShape(const StoredMotion& m, const std::string& what) {
  if (!m.point_parts.empty() && m.point_parts.size() != m.point_names.size())
    return Status::InvalidArgument(what + ": " + std::to_string(m.point_parts.size()) +
                                   " point parts for " +
                                   std::to_string(m.point_names.size()) + " point names");
  if (!m.point_parents.empty()) {
    if (m.point_parents.size() != m.point_names.size())
      return Status::InvalidArgument(what + ": " + std::to_string(m.point_parents.size()) +
                                     " point parents for " +
                                     std::to_string(m.point_names.size()) + " point names");
    for (size_t i = 0; i < m.point_parents.size(); ++i) {
      const int parent = m.point_parents[i];
      if (parent < -1 || parent >= static_cast<int>(m.point_names.size()) ||
          parent == static_cast<int>(i))
        return Status::InvalidArgument(what + ": point " + std::to_string(i) +
                                       " has parent " + std::to_string(parent) +
                                       ", not -1 or another point's index");
    }
  }
  const MotionModel& model = m.model;
  if (m.segment_features.size() != model.segments.size())
    return Status::InvalidArgument(what + ": " + std::to_string(m.segment_features.size()) +
                                   " feature vectors for " +
                                   std::to_string(model.segments.size()) + " segments");
  for (size_t i = 0; i < model.segments.size(); ++i) {
    if (m.segment_features[i].size() != static_cast<size_t>(kFeatureDims))
      return Status::InvalidArgument(what + ": segment " + std::to_string(i) + " has " +
                                     std::to_string(m.segment_features[i].size()) +
                                     " features, expected " + std::to_string(kFeatureDims));
    const Eigen::MatrixXd& w = model.segments[i].weights;
    if (w.rows() > std::numeric_limits<int32_t>::max() ||
        w.cols() > std::numeric_limits<int32_t>::max())
      return Status::InvalidArgument(what + ": segment " + std::to_string(i) +
                                     " weights are too large");
  }
  if (!m.whole_features.empty() && m.whole_features.size() != static_cast<size_t>(kFeatureDims))
    return Status::InvalidArgument(what + ": the whole motion has " +
                                   std::to_string(m.whole_features.size()) + " features");
  const int frames = m.frames != 0 ? m.frames : model.frames;
  const double fps = m.fps > 0 ? m.fps : model.fps;
  for (int s = 0; s < kWindowScales; ++s) {
    const size_t have = m.window_features[s].size();
    if (have == 0) continue;
    const size_t windows = fps > 0 ? WindowSpans(frames, fps, s).size() : 0;
    if (have != windows * kFeatureDims)
      return Status::InvalidArgument(what + ": window scale " + std::to_string(s) + " has " +
                                     std::to_string(have) + " values for " +
                                     std::to_string(windows) + " windows");
  }
  if (m.source.size() > 0 &&
      (m.source.cols() != 3 * static_cast<Eigen::Index>(m.point_names.size()) ||
       (m.frames != 0 && m.source.rows() != m.frames)))
    return Status::InvalidArgument(what + ": the source has " + std::to_string(m.source.rows()) +
                                   " x " + std::to_string(m.source.cols()) + " values for " +
                                   std::to_string(m.frames) + " frames of " +
                                   std::to_string(m.point_names.size()) + " points");
  return Status::OK();
}

Status InsertSegments(sqlite3* db, int64_t id, const StoredMotion& m, const std::string& what) {
  Stmt st(db);
  MOTIONDB_RETURN_IF_ERROR(st.Prepare(
      "INSERT INTO segments (motion_id, idx, start, \"end\", frequencies, "
      "basis_kind, oscillators, per_axis, sharpness, weights, features, "
      "relative_error, rmse_mm, mpjpe_mm, origin, features_version, center_kind, "
      "center_p0) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
      what + ": inserting segments"));
  for (size_t i = 0; i < m.model.segments.size(); ++i) {
    const SegmentModel& s = m.model.segments[i];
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
    MOTIONDB_RETURN_IF_ERROR(st.BindBlob(11, EncodeFloats(m.segment_features[i])));
    MOTIONDB_RETURN_IF_ERROR(st.BindDouble(12, s.relative_error));
    MOTIONDB_RETURN_IF_ERROR(st.BindDouble(13, s.rmse_mm));
    MOTIONDB_RETURN_IF_ERROR(st.BindDouble(14, s.mpjpe_mm));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(15, s.origin));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(16, kFeaturesVersion));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(17, static_cast<int>(s.basis.centers)));
    MOTIONDB_RETURN_IF_ERROR(st.BindDouble(18, s.basis.center_p0));
    MOTIONDB_RETURN_IF_ERROR(st.Run());
    MOTIONDB_RETURN_IF_ERROR(st.Reset());
  }
  return Status::OK();
}

Status InsertWindows(sqlite3* db, int64_t id,
                     const std::array<std::vector<float>, kWindowScales>& windows,
                     const std::string& what) {
  Stmt st(db);
  MOTIONDB_RETURN_IF_ERROR(
      st.Prepare("INSERT INTO windows (motion_id, scale, features) VALUES (?, ?, ?)",
                 what + ": inserting windows"));
  for (int s = 0; s < kWindowScales; ++s) {
    if (windows[s].empty()) continue;
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(1, id));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(2, s));
    MOTIONDB_RETURN_IF_ERROR(st.BindBlob(3, EncodeFloats(windows[s])));
    MOTIONDB_RETURN_IF_ERROR(st.Run());
    MOTIONDB_RETURN_IF_ERROR(st.Reset());
  }
  return Status::OK();
}

Status DeleteSegmentsAndWindows(sqlite3* db, int64_t id, const std::string& what) {
  for (const char* sql : {"DELETE FROM segments WHERE motion_id = ?",
                          "DELETE FROM windows WHERE motion_id = ?"}) {
    Stmt st(db);
    MOTIONDB_RETURN_IF_ERROR(st.Prepare(sql, what));
    MOTIONDB_RETURN_IF_ERROR(st.BindInt(1, id));
    MOTIONDB_RETURN_IF_ERROR(st.Run());
  }
  return Status::OK();
}

}  // namespace motiondb
