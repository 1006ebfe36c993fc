// RunMain: `motiondb COMMAND ...` dispatch and the top-level help.
#include <iostream>
#include <string>
#include <vector>

#include "clients/cli/commands.h"
#include "clients/cli/command_line.h"

namespace motiondb {
namespace cli {

namespace {

struct Command {
  const char* name;
  int (*run)(const Args&);
  const char* summary;
};

const Command kCommands[] = {
    {"inspect", RunInspect, "show a motion file's frames, rate and joints"},
    {"fit", RunFit, "fit a centralized network to a file; report the error"},
    {"convert", RunConvert, "write a motion file's positions as CSV or TRC"},
    {"synth", RunSynth, "write a synthetic (generated) BVH corpus"},
    {"extend", RunExtend, "continue a motion file past its last frame"},
    {"ingest", RunIngest, "upload files/directories to the server"},
    {"query", RunQuery, "find the moments of stored motions like a motion, with spans"},
    {"reconstruct", RunReconstruct, "write a stored motion's reconstruction"},
    {"generate", RunGenerate, "play stored motions' generators: retimed, looped, switched"},
    {"list", RunList, "list stored motions"},
    {"info", RunInfo, "show one stored motion"},
    {"delete", RunDelete, "delete a stored motion"},
    {"stats", RunStats, "catalog counts and integrity"},
    {"resegment", RunResegment, "refit stored motions from their kept recordings"},
};

std::string TopUsage() {
  std::string s =
      "usage: motiondb COMMAND [ARGS...]   (motiondb COMMAND --help for "
      "details)\n\nOffline commands read files locally; the others talk to "
      "motiondb-server\n(--server HOST:PORT, default 127.0.0.1:50051; "
      "--token TOKEN).\n\ncommands:\n";
  for (const Command& c : kCommands) {
    std::string name = c.name;
    s += "  " + name + std::string(13 - name.size(), ' ') + c.summary + "\n";
  }
  s +=
      "\nexit codes: 0 ok, 1 runtime or server error, 2 usage error or bad "
      "input\n";
  return s;
}

}  // namespace

int RunMain(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << TopUsage();
    return kExitUsage;
  }
  const std::string command = argv[1];
  if (command == "--help" || command == "-h" || command == "help") {
    std::cout << TopUsage();
    return kExitOk;
  }
  if (command == "--version") {
    std::cout << "motiondb 0.1.0\n";
    return kExitOk;
  }
  Args args(argv + 2, argv + argc);
  for (const Command& c : kCommands) {
    if (command == c.name) return c.run(args);
  }
  std::cerr << "motiondb: unknown command '" << command
            << "' (argument 1); run 'motiondb --help'\n";
  return kExitUsage;
}

}  // namespace cli
}  // namespace motiondb
