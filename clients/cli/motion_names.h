// The motion names `ingest --names stem|path` gives the files of one run.
#ifndef MOTIONDB_CLIENTS_CLI_MOTION_NAMES_H_
#define MOTIONDB_CLIENTS_CLI_MOTION_NAMES_H_

#include <string>
#include <vector>

#include "core/base/status.h"

namespace motiondb {
namespace cli {

enum class NameMode {
  kStem,  // the file name without its extension (the server's default)
  kPath,  // the path below the ingested folder without the extension
};

// "stem" or "path"; false for anything else.
bool ParseNameMode(const std::string& text, NameMode* mode);

// One file of an ingest run and where it was found.
struct IngestFile {
  std::string path;  // as opened, e.g. "data/sub/x.bvh"
  std::string root;  // the directory argument it was found under ("data");
                     // empty for a file named on the command line
};

// Fills *names with one motion name per file, in order.
//   kStem: Stem(BaseName(path)), what the server names an upload by default.
//   kPath: the path of the file below its root with '/' between folders and
//     without the extension ("sub/x"); a file without a root gets its stem.
//     Where two or more files would share a name, each of them gets its
//     extension as written appended ("x.amc", "x.c3d").
// Returns InvalidArgument (naming both files) when two files would still
// share a name, or when a file is not below its root; *names is then
// unspecified.
Status MotionNamesFor(const std::vector<IngestFile>& files, NameMode mode,
                      std::vector<std::string>* names);

}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_MOTION_NAMES_H_
