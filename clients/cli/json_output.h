// --json output of the commands: nlohmann-json objects that keep their keys
// in insertion order (the order CONTRACT.md lists them).
#ifndef MOTIONDB_CLIENTS_CLI_JSON_OUTPUT_H_
#define MOTIONDB_CLIENTS_CLI_JSON_OUTPUT_H_

#include <string>

#include <nlohmann/json.hpp>

namespace motiondb {
namespace cli {

using Json = nlohmann::ordered_json;

// One line of JSON text. Invalid UTF-8 in strings becomes U+FFFD so the
// output is always valid JSON; NaN and infinities become null.
std::string JsonText(const Json& value);

// Writes JsonText(value) and a newline to stdout.
void PrintJson(const Json& value);

}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_JSON_OUTPUT_H_
