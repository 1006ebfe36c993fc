// Command-line flags for one `motiondb` subcommand: declared up front, parsed
// from the arguments after the subcommand name, with one-line errors that
// name the offending flag and its argument position.
#ifndef MOTIONDB_CLIENTS_CLI_FLAGS_H_
#define MOTIONDB_CLIENTS_CLI_FLAGS_H_

#include <map>
#include <string>
#include <vector>

namespace motiondb {
namespace cli {

// Exit codes of every command (CONTRACT.md).
constexpr int kExitOk = 0;
constexpr int kExitRuntime = 1;  // runtime or server error
constexpr int kExitUsage = 2;    // usage error or bad input

class FlagParser {
 public:
  // `command` is the subcommand name ("query"); `synopsis` follows
  // "usage: motiondb " in --help; `summary` is one line of description.
  FlagParser(std::string command, std::string synopsis, std::string summary);

  // A flag taking a value: "--name VALUE" or "--name=VALUE". `name` is
  // given with its dashes ("--out", "-k"). The last occurrence wins.
  void AddValue(const std::string& name, const std::string& value_name,
                const std::string& help);
  // A flag without value: "--json".
  void AddBool(const std::string& name, const std::string& help);
  // Positional arguments are accepted only when allowed (default: none).
  void AllowPositional(const std::string& name, const std::string& help);

  // Parses `args` (the arguments after the subcommand). Returns false and
  // stores a one-line message in *error on an unknown flag, a missing
  // value or an unexpected positional argument. "--help"/"-h" is always
  // accepted and sets help().
  bool Parse(const std::vector<std::string>& args, std::string* error);

  bool help() const { return help_; }
  bool Has(const std::string& name) const;
  // The flag's value, or `fallback` when absent.
  std::string Get(const std::string& name,
                  const std::string& fallback = "") const;
  // 1-based position of the flag among the command's arguments (0 if
  // absent); used to point at the flag in error messages.
  int Position(const std::string& name) const;
  const std::vector<std::string>& positional() const { return positional_; }
  // 1-based positions of positional() entries.
  const std::vector<int>& positional_positions() const {
    return positional_pos_;
  }

  // Full --help text.
  std::string Usage() const;
  const std::string& command() const { return command_; }

 private:
  struct Spec {
    std::string name;
    bool takes_value = false;
    std::string value_name;
    std::string help;
  };
  const Spec* Find(const std::string& name) const;

  std::string command_;
  std::string synopsis_;
  std::string summary_;
  std::vector<Spec> specs_;
  std::string positional_name_;
  std::string positional_help_;
  bool allow_positional_ = false;

  bool help_ = false;
  std::map<std::string, std::string> values_;
  std::map<std::string, int> positions_;
  std::vector<std::string> positional_;
  std::vector<int> positional_pos_;
};

// Prints "motiondb <command>: <message>" on stderr and returns kExitUsage.
int UsageError(const std::string& command, const std::string& message);

// Parses `args` into *flags; returns -1 to continue, or the exit code after
// printing the help (--help) or reporting a usage error.
int ParseFlags(FlagParser* flags, const std::vector<std::string>& args);

// Strict number parsing for flag values. On failure they store a message
// naming `flag`, the text and the accepted range in *error.
bool ParseIntFlag(const std::string& flag, const std::string& text,
                  long long min_value, long long max_value, long long* out,
                  std::string* error);
bool ParseDoubleFlag(const std::string& flag, const std::string& text,
                     double min_value, double max_value, double* out,
                     std::string* error);
// Comma-separated integers, e.g. "--segments 300,600".
bool ParseIntListFlag(const std::string& flag, const std::string& text,
                      std::vector<int>* out, std::string* error);
// Comma-separated non-empty names, e.g. "--frequency-markers LeftHand,Head".
bool ParseNameListFlag(const std::string& flag, const std::string& text,
                       std::vector<std::string>* out, std::string* error);

}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_FLAGS_H_
