// Helpers shared by the command implementations (internal to clients/cli).
#ifndef MOTIONDB_CLIENTS_CLI_COMMAND_UTIL_H_
#define MOTIONDB_CLIENTS_CLI_COMMAND_UTIL_H_

#include <string>

#include "clients/cli/flags.h"
#include "core/base/motion.h"
#include "core/io/motion_io.h"
#include "core/base/status.h"

namespace motiondb {
namespace cli {

// Exit code for a failed core call: bad input (InvalidArgument, NotFound,
// Corruption, IOError, Unimplemented, AlreadyExists) is 2, the rest 1.
int ExitCodeFor(const Status& status);

// Prints "motiondb <command>: <message>" and returns ExitCodeFor(status).
int ReportStatus(const std::string& command, const Status& status);

// Reads --format (auto|bvh|amc|c3d|trc|csv), --asf and --fps into *options.
// Returns false with a message naming the flag on a bad value.
bool ReadOptionsFromFlags(const FlagParser& flags, ReadOptions* options,
                          std::string* error);

// Adds the --format, --asf and --fps flags of commands that read files.
void AddReadFlags(FlagParser* flags);


}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_COMMAND_UTIL_H_
