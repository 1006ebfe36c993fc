#include "index/catalog_schema.h"

#include <string>

#include "index/sqlite_util.h"

namespace motiondb {

namespace {

constexpr int kSchemaVersion = 7;

constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE motions (
  id             INTEGER PRIMARY KEY,
  name           TEXT NOT NULL UNIQUE,
  label          TEXT NOT NULL DEFAULT '',
  source_file    TEXT NOT NULL DEFAULT '',
  source_format  TEXT NOT NULL DEFAULT '',
  content_hash   TEXT UNIQUE,            -- NULL when unknown
  fps            REAL,
  frames         INTEGER NOT NULL,
  points         INTEGER NOT NULL,
  point_names    TEXT NOT NULL,          -- JSON array of strings
  point_parts    BLOB NOT NULL,          -- int32 LE per point (or empty)
  fit_settings   TEXT NOT NULL DEFAULT '',
  relative_error REAL,
  mpjpe_mm       REAL,
  fit_seconds    REAL,
  created        INTEGER NOT NULL        -- unix seconds
);
CREATE TABLE segments (
  motion_id      INTEGER NOT NULL REFERENCES motions(id) ON DELETE CASCADE,
  idx            INTEGER NOT NULL,
  start          INTEGER NOT NULL,
  "end"          INTEGER NOT NULL,
  frequencies    BLOB NOT NULL,          -- float64 LE per oscillator
  basis_kind     INTEGER NOT NULL,
  oscillators    INTEGER NOT NULL,
  per_axis       INTEGER NOT NULL,
  sharpness      REAL,
  weights        BLOB NOT NULL,          -- int32 rows, cols; float64 LE
  features       BLOB NOT NULL,          -- float32 LE per dimension
  relative_error REAL,
  rmse_mm        REAL,
  mpjpe_mm       REAL,
  PRIMARY KEY (motion_id, idx)
);
)sql";

// A forward step from version - 1 to `version`, run inside one transaction
// together with the user_version bump. To add version 2: write
// MigrateToV2(sqlite3*), append {2, MigrateToV2} and set kSchemaVersion = 2.
struct Migration {
  int version;
  Status (*apply)(sqlite3* db);
};

Status MigrateToV1(sqlite3* db) {
  return Exec(db, kSchemaV1, "creating schema version 1");
}

// Version 2: segments joined by a cross-fade (core/model/fit.h). A segment's
// network has its own time origin (NULL in version-1 rows: its start), and
// a motion records the blend half-width (0: no blending, as in version 1).
Status MigrateToV2(sqlite3* db) {
  return Exec(db,
              "ALTER TABLE segments ADD COLUMN origin INTEGER;"
              "ALTER TABLE motions ADD COLUMN blend_frames INTEGER NOT NULL "
              "DEFAULT 0;",
              "migrating to schema version 2");
}

// Version 3: the feature layout a segment's features were computed with
// (kFeaturesVersion of core/features/features.h); version-2 rows hold layout 1.
// MotionStore::Open recomputes stale features from the stored networks.
Status MigrateToV3(sqlite3* db) {
  return Exec(db,
              "ALTER TABLE segments ADD COLUMN features_version INTEGER NOT "
              "NULL DEFAULT 1;",
              "migrating to schema version 3");
}

// Version 4: sub-sequence retrieval and re-segmenting. A motion keeps its
// recording (NULL when stored before: only its network is left), how it
// was segmented ('' before), the whole motion's features and, per window
// scale, its windows' features (core/features/window_features.h); features_version
// 0 marks motions whose features MotionStore::Open must compute.
Status MigrateToV4(sqlite3* db) {
  return Exec(db,
              "ALTER TABLE motions ADD COLUMN source BLOB;"
              "ALTER TABLE motions ADD COLUMN features BLOB;"
              "ALTER TABLE motions ADD COLUMN features_version INTEGER NOT NULL "
              "DEFAULT 0;"
              "ALTER TABLE motions ADD COLUMN segmentation TEXT NOT NULL "
              "DEFAULT '';"
              "CREATE TABLE windows ("
              "  motion_id INTEGER NOT NULL REFERENCES motions(id) ON DELETE CASCADE,"
              "  scale     INTEGER NOT NULL,"
              "  features  BLOB NOT NULL,"  // float32 LE, kFeatureDims per window
              "  PRIMARY KEY (motion_id, scale));",
              "migrating to schema version 4");
}

// Version 5: content hashes are SHA-256 (core/io/content_hash.h). Every
// hash stored before was FNV-1a 64 and moves to legacy_hash, where lookups
// still find it. The SHA-256 of those uploads cannot be computed here: the
// kept sources are quantised positions, not the uploaded bytes. A row gets
// its SHA-256 when the same content is uploaded again
// (Catalog::AdoptContentHash).
Status MigrateToV5(sqlite3* db) {
  return Exec(db,
              "ALTER TABLE motions ADD COLUMN legacy_hash TEXT;"
              "UPDATE motions SET legacy_hash = content_hash, content_hash = NULL "
              "WHERE content_hash IS NOT NULL;"
              "CREATE UNIQUE INDEX motions_legacy_hash ON motions(legacy_hash);",
              "migrating to schema version 5");
}

// Version 6: a segment's centers (CenterKind of core/model/fit.h) and the
// p0 of nonlinear ones; rows stored before hold harmonic centers.
Status MigrateToV6(sqlite3* db) {
  return Exec(db,
              "ALTER TABLE segments ADD COLUMN center_kind INTEGER NOT NULL DEFAULT 0;"
              "ALTER TABLE segments ADD COLUMN center_p0 REAL NOT NULL DEFAULT 0;",
              "migrating to schema version 6");
}

// Version 7: the rig's hierarchy (Motion::point_parents), int32 LE per
// point; NULL when the source had none (markers) or was stored before.
Status MigrateToV7(sqlite3* db) {
  return Exec(db, "ALTER TABLE motions ADD COLUMN point_parents BLOB;",
              "migrating to schema version 7");
}

constexpr Migration kMigrations[] = {
    {1, MigrateToV1},
    {2, MigrateToV2},
    {3, MigrateToV3},
    {4, MigrateToV4},
    {5, MigrateToV5},
    {6, MigrateToV6},
    {7, MigrateToV7},
};
static_assert(sizeof(kMigrations) / sizeof(kMigrations[0]) == kSchemaVersion,
              "one migration per schema version");

// Indexes that only speed reads up, made when missing. Not a schema
// version: they change no stored value, so a build of the same version
// without them opens the file as before (and SQLite keeps them current).
// segments_index_rows holds what MotionStore::Open reads of every segment
// (Catalog::ListStaleFeatures, ReadMotionIndex), so Open scans it instead
// of the rows, whose weights come first: about 90 bytes a segment instead
// of 12 kB (1.2 GB at 100k segments, read twice per Open without it).
Status CreateReadIndexes(sqlite3* db, const std::string& path) {
  return Exec(db,
              "CREATE INDEX IF NOT EXISTS segments_index_rows ON segments"
              "(motion_id, idx, start, features_version, features);",
              "indexing the segments of " + path);
}

}  // namespace

Status MigrateCatalog(sqlite3* db, const std::string& path) {
  int64_t version = 0;
  MOTIONDB_RETURN_IF_ERROR(QueryInt(db, "PRAGMA user_version", &version));
  if (version > kSchemaVersion) {
    return Status::Unimplemented(
        path + " has schema version " + std::to_string(version) +
        "; this build of MotionDB supports up to " +
        std::to_string(kSchemaVersion));
  }
  for (const Migration& m : kMigrations) {
    if (m.version <= version) continue;
    const std::string what = "migrating " + path + " to schema version " +
                             std::to_string(m.version);
    Transaction txn(db);
    MOTIONDB_RETURN_IF_ERROR(txn.Begin(what));
    // Another process may have migrated while we waited for the lock.
    int64_t now = 0;
    MOTIONDB_RETURN_IF_ERROR(QueryInt(db, "PRAGMA user_version", &now));
    if (now >= m.version) {
      version = now;
      continue;  // rolls back the empty transaction
    }
    MOTIONDB_RETURN_IF_ERROR(m.apply(db));
    // PRAGMA takes no bound parameters; the value is our own constant.
    const std::string bump = "PRAGMA user_version = " + std::to_string(m.version);
    MOTIONDB_RETURN_IF_ERROR(Exec(db, bump.c_str(), what));
    MOTIONDB_RETURN_IF_ERROR(txn.Commit(what));
    version = m.version;
  }
  return CreateReadIndexes(db, path);
}

}  // namespace motiondb
