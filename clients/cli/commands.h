// The `motiondb` subcommands. Each takes the arguments after its own name,
// writes results to stdout and one-line errors to stderr, and returns the
// process exit code (0 ok, 1 runtime/server error, 2 usage or bad input).
#ifndef MOTIONDB_CLIENTS_CLI_COMMANDS_H_
#define MOTIONDB_CLIENTS_CLI_COMMANDS_H_

#include <string>
#include <vector>

namespace motiondb {
namespace cli {

using Args = std::vector<std::string>;

// Offline commands, no server needed; each in <name>_command.cc.
int RunInspect(const Args& args);
int RunFit(const Args& args);
int RunConvert(const Args& args);
int RunSynth(const Args& args);
int RunExtend(const Args& args);

// Client commands: talk to a motiondb-server; each in <name>_command.cc.
int RunIngest(const Args& args);
int RunQuery(const Args& args);
int RunReconstruct(const Args& args);
int RunList(const Args& args);
int RunInfo(const Args& args);
int RunDelete(const Args& args);
int RunStats(const Args& args);
int RunResegment(const Args& args);
int RunGenerate(const Args& args);

// Dispatches argv[1] to the subcommand (motiondb_main.cc calls this).
int RunMain(int argc, char** argv);

}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_COMMANDS_H_
