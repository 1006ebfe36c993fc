// The catalog's SQLite schema and its forward migrations (internal to
// index/).
#ifndef MOTIONDB_INDEX_CATALOG_SCHEMA_H_
#define MOTIONDB_INDEX_CATALOG_SCHEMA_H_

#include <sqlite3.h>

#include <string>

#include "core/base/status.h"

namespace motiondb {

// Brings the database at `path` to the current schema version, one
// transaction per version step, then makes the indexes that only speed
// reads up when they are missing; Unimplemented for a newer database.
Status MigrateCatalog(sqlite3* db, const std::string& path);

}  // namespace motiondb

#endif  // MOTIONDB_INDEX_CATALOG_SCHEMA_H_
