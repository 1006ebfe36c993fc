// Helpers shared by the command implementations (internal to clients/cli).
#ifndef MOTIONDB_CLIENTS_CLI_COMMAND_UTIL_H_
#define MOTIONDB_CLIENTS_CLI_COMMAND_UTIL_H_

#include <string>
#include <vector>

#include "clients/cli/command_line.h"
#include "core/base/motion.h"
#include "core/base/status.h"
#include "core/io/motion_io.h"

namespace motiondb {
namespace cli {

// Exit code for a failed core call: bad input (InvalidArgument, NotFound,
// Corruption, IOError, Unimplemented, AlreadyExists) is 2, the rest 1.
int ExitCodeFor(const Status& status);

// Prints "motiondb <command>: <message>" and returns ExitCodeFor(status).
int ReportStatus(const std::string& command, const Status& status);

// `v` with `digits` digits after the point ("%.*f"), for text output.
std::string Fixed(double v, int digits);

// The --format, --asf, --fps and --body-parts flags of commands that read
// files, and the FILE argument of the offline commands.
struct ReadFlags {
  std::vector<std::string> files;
  std::string format = "auto";
  std::string asf;
  double fps = 0.0;
  std::string body_parts;
  CLI::Option* asf_option = nullptr;
  CLI::Option* fps_option = nullptr;
  CLI::Option* body_parts_option = nullptr;
};

// Adds FILE and the read flags to `app`; values go to *flags.
void AddReadFlags(CLI::App* app, ReadFlags* flags);

// Reads the parsed read flags into *options. Returns false with a message
// naming the flag on a bad value.
bool ReadOptionsFromFlags(const ReadFlags& flags, ReadOptions* options,
                          std::string* error);

// Parses `args` for an offline command that takes exactly one FILE; returns
// -1 to continue, or an exit code (help printed, usage error reported).
int ParseWithOneFile(CLI::App* app, const ReadFlags& flags,
                     const std::vector<std::string>& args);

// Loads flags.files[0] with the read flags (body parts guessed when the
// file names none); returns -1 on success, else the exit code after
// reporting the error.
int LoadMotion(const std::string& command, const ReadFlags& flags,
               Motion* motion);

}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_COMMAND_UTIL_H_
