// Command lines of the `motiondb` subcommands, parsed with CLI11: help in
// the "usage: motiondb ..." form and usage errors as one stderr line that
// names the flag (CONTRACT.md exit code 2).
#ifndef MOTIONDB_CLIENTS_CLI_COMMAND_LINE_H_
#define MOTIONDB_CLIENTS_CLI_COMMAND_LINE_H_

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace motiondb {
namespace cli {

// Exit codes of every command (CONTRACT.md).
constexpr int kExitOk = 0;
constexpr int kExitRuntime = 1;  // runtime or server error
constexpr int kExitUsage = 2;    // usage error or bad input

// Names `app` after the subcommand ("query"), sets the text --help prints
// ("usage: motiondb <synopsis>", then `summary`), and makes a repeated flag
// keep its last value.
void SetUpCommand(CLI::App* app, const std::string& command,
                  const std::string& synopsis, const std::string& summary);

// Parses `args` (the arguments after the subcommand). Returns -1 to
// continue, else the exit code after printing the help (--help, -h) or
// reporting a usage error (unknown flag, missing value, bad value).
int ParseCommand(CLI::App* app, const std::vector<std::string>& args);

// Prints "motiondb <command>: <message>" on stderr and returns kExitUsage.
int UsageError(const std::string& command, const std::string& message);

// Checks for option values, to pass to CLI::Option::transform. They accept
// only base-10 integers (resp. finite numbers) in [min_value, max_value];
// the error names the text and the range (CLI11 prefixes the flag). They
// rewrite the text into a form CLI11 converts exactly, so they must be
// transforms: check() would discard the rewrite.
CLI::Validator IntRange(long long min_value, long long max_value);
CLI::Validator NumberRange(double min_value, double max_value);

// Strict number parsing with the same messages, naming `flag`, for values
// taken apart after parsing (list items, part=weight pairs).
bool ParseIntValue(const std::string& flag, const std::string& text,
                   long long min_value, long long max_value, long long* out,
                   std::string* error);
bool ParseNumberValue(const std::string& flag, const std::string& text,
                      double min_value, double max_value, double* out,
                      std::string* error);
// Comma-separated integers >= 0, e.g. "--segments 300,600".
bool ParseIntList(const std::string& flag, const std::string& text,
                  std::vector<int>* out, std::string* error);
// Comma-separated non-empty names, e.g. "--frequency-markers LeftHand,Head".
bool ParseNameList(const std::string& flag, const std::string& text,
                   std::vector<std::string>* out, std::string* error);

}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_COMMAND_LINE_H_
