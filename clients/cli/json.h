// A tiny JSON writer (correct string escaping, round-trip number formatting)
// for the CLI's --json output, and a small reader used by tests and scripts
// that consume that output. No external JSON library.
#ifndef MOTIONDB_CLIENTS_CLI_JSON_H_
#define MOTIONDB_CLIENTS_CLI_JSON_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace motiondb {
namespace cli {

// Appends `s` to *out as a quoted JSON string. Control characters are
// escaped; invalid UTF-8 bytes become U+FFFD so the output is valid JSON.
void AppendJsonString(std::string_view s, std::string* out);
// Shortest text that reads back as exactly `v`; integral values keep a
// ".0" (120.0); NaN and infinities become null (JSON has no such numbers).
std::string JsonNumber(double v);

// Streaming writer: `{"a": 1, "b": [true, null]}`. Commas and ": " are
// inserted automatically. Misuse (a value where a key is needed) is a bug
// and is not diagnosed.
class JsonWriter {
 public:
  JsonWriter& BeginObject();
  JsonWriter& EndObject();
  JsonWriter& BeginArray();
  JsonWriter& EndArray();
  JsonWriter& Key(std::string_view key);
  JsonWriter& String(std::string_view value);
  JsonWriter& Double(double value);
  JsonWriter& Int(int64_t value);
  JsonWriter& Bool(bool value);
  JsonWriter& Null();
  // Shorthands for Key(k).X(v).
  JsonWriter& KeyString(std::string_view k, std::string_view v) {
    return Key(k).String(v);
  }
  JsonWriter& KeyDouble(std::string_view k, double v) {
    return Key(k).Double(v);
  }
  JsonWriter& KeyInt(std::string_view k, int64_t v) { return Key(k).Int(v); }
  JsonWriter& KeyBool(std::string_view k, bool v) { return Key(k).Bool(v); }

  const std::string& str() const { return out_; }

 private:
  void BeforeValue();
  std::string out_;
  // One entry per open container: true until its first element.
  std::vector<bool> first_;
  bool after_key_ = false;
};

// Parsed JSON value (for tests and tooling; not performance critical).
struct JsonValue {
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };
  Type type = Type::kNull;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<JsonValue> array;
  std::vector<std::pair<std::string, JsonValue>> object;  // in input order

  bool is_null() const { return type == Type::kNull; }
  bool is_number() const { return type == Type::kNumber; }
  bool is_string() const { return type == Type::kString; }
  bool is_array() const { return type == Type::kArray; }
  bool is_object() const { return type == Type::kObject; }
  // The member named `key`, or nullptr (also when this is not an object).
  const JsonValue* Find(std::string_view key) const;
};

// Parses one JSON document (surrounding whitespace allowed). Returns false
// and stores "byte N: <problem>" in *error on malformed input.
bool ParseJson(std::string_view text, JsonValue* value, std::string* error);

}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_JSON_H_
