// The catalog's rows (internal to index/): motion rows and their segment
// and window rows, read and written inside the caller's transaction.
#ifndef MOTIONDB_INDEX_CATALOG_ROWS_H_
#define MOTIONDB_INDEX_CATALOG_ROWS_H_

#include <sqlite3.h>

#include <cstdint>
#include <string>

#include "core/base/status.h"
#include "index/catalog.h"
#include "index/sqlite_util.h"

namespace motiondb {

// The columns ReadMotionRow reads, in its order.
constexpr const char* kMotionColumns =
    "id, name, label, source_file, source_format, content_hash, fps, frames, "
    "points, point_names, point_parts, fit_settings, relative_error, "
    "mpjpe_mm, fit_seconds, created, blend_frames, segmentation, "
    "source IS NOT NULL, features, legacy_hash, point_parents";

// What Open reads of every segment (ReadMotionIndex) and the stale-feature
// check (ListStaleFeatures); both scan the index segments_index_rows
// (catalog_schema.cc), never the segment rows.
constexpr const char* kIndexRowsSql =
    "SELECT motion_id, idx, start, features FROM segments ORDER BY motion_id, idx";
constexpr const char* kStaleFeaturesSql =
    "SELECT id FROM motions WHERE features_version != ? OR id IN "
    "(SELECT motion_id FROM segments WHERE features_version != ?) ORDER BY id";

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

// The network of a segment row from its basis_kind, oscillators, per_axis,
// sharpness, center_kind and center_p0 columns; Corruption naming `what`
// for an unknown basis or center kind.
Status BasisFromColumns(int64_t kind, int64_t oscillators, int64_t per_axis,
                        double sharpness, int64_t centers, double center_p0,
                        const std::string& what, BasisSpec* basis);

// A motion row selected with kMotionColumns (segments not loaded).
Status ReadMotionRow(const Stmt& st, StoredMotion* m);
// The segments of motion m->id, in order, with their features.
Status LoadSegments(sqlite3* db, StoredMotion* m);

// InvalidArgument (prefixed by `what`) unless the motion's feature vectors
// and source fit its segments, points and frames (Catalog::PutMotion).
Status CheckStoredShape(const StoredMotion& m, const std::string& what);
// Inserts the segment rows and window rows of motion `id`.
Status InsertSegments(sqlite3* db, int64_t id, const StoredMotion& m, const std::string& what);
Status InsertWindows(sqlite3* db, int64_t id,
                     const std::array<std::vector<float>, kWindowScales>& windows,
                     const std::string& what);
// Deletes the segment and window rows of motion `id`.
Status DeleteSegmentsAndWindows(sqlite3* db, int64_t id, const std::string& what);

}  // namespace motiondb

#endif  // MOTIONDB_INDEX_CATALOG_ROWS_H_
