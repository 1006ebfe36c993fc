#include "clients/cli/flags.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <utility>

namespace motiondb {
namespace cli {

FlagParser::FlagParser(std::string command, std::string synopsis,
                       std::string summary)
    : command_(std::move(command)),
      synopsis_(std::move(synopsis)),
      summary_(std::move(summary)) {}

void FlagParser::AddValue(const std::string& name,
                          const std::string& value_name,
                          const std::string& help) {
  specs_.push_back(Spec{name, true, value_name, help});
}

void FlagParser::AddBool(const std::string& name, const std::string& help) {
  specs_.push_back(Spec{name, false, "", help});
}

void FlagParser::AllowPositional(const std::string& name,
                                 const std::string& help) {
  allow_positional_ = true;
  positional_name_ = name;
  positional_help_ = help;
}

const FlagParser::Spec* FlagParser::Find(const std::string& name) const {
  for (const Spec& s : specs_) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

bool FlagParser::Parse(const std::vector<std::string>& args,
                       std::string* error) {
  bool only_positional = false;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    const int pos = static_cast<int>(i) + 1;
    const bool looks_like_flag =
        !only_positional && arg.size() > 1 && arg[0] == '-';
    if (!looks_like_flag) {
      if (!allow_positional_) {
        *error = "unexpected argument '" + arg + "' (argument " +
                 std::to_string(pos) + ")";
        return false;
      }
      positional_.push_back(arg);
      positional_pos_.push_back(pos);
      continue;
    }
    if (arg == "--") {
      only_positional = true;
      continue;
    }
    if (arg == "--help" || arg == "-h") {
      help_ = true;
      continue;
    }
    std::string name = arg;
    std::string value;
    bool inline_value = false;
    const size_t eq = arg.find('=');
    if (arg.rfind("--", 0) == 0 && eq != std::string::npos) {
      name = arg.substr(0, eq);
      value = arg.substr(eq + 1);
      inline_value = true;
    }
    const Spec* spec = Find(name);
    if (spec == nullptr) {
      *error = "unknown flag '" + name + "' (argument " + std::to_string(pos) +
               "); see 'motiondb " + command_ + " --help'";
      return false;
    }
    if (spec->takes_value) {
      if (!inline_value) {
        if (i + 1 >= args.size()) {
          *error = "flag " + name + " needs a value " + spec->value_name +
                   " (argument " + std::to_string(pos) + ")";
          return false;
        }
        value = args[++i];
      }
    } else if (inline_value) {
      *error = "flag " + name + " takes no value (argument " +
               std::to_string(pos) + ")";
      return false;
    }
    values_[name] = value;
    positions_[name] = pos;
  }
  return true;
}

bool FlagParser::Has(const std::string& name) const {
  return values_.count(name) != 0;
}

std::string FlagParser::Get(const std::string& name,
                            const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

int FlagParser::Position(const std::string& name) const {
  auto it = positions_.find(name);
  return it == positions_.end() ? 0 : it->second;
}

std::string FlagParser::Usage() const {
  std::ostringstream out;
  out << "usage: motiondb " << synopsis_ << "\n\n" << summary_ << "\n";
  if (allow_positional_ || !specs_.empty()) out << "\n";
  size_t width = 0;
  std::vector<std::pair<std::string, std::string>> rows;
  if (allow_positional_) rows.emplace_back(positional_name_, positional_help_);
  for (const Spec& s : specs_) {
    rows.emplace_back(s.takes_value ? s.name + " " + s.value_name : s.name,
                      s.help);
  }
  rows.emplace_back("--help", "print this help and exit");
  for (const auto& r : rows) width = std::max(width, r.first.size());
  for (const auto& r : rows) {
    out << "  " << r.first << std::string(width - r.first.size() + 2, ' ')
        << r.second << "\n";
  }
  return out.str();
}

int UsageError(const std::string& command, const std::string& message) {
  std::cerr << "motiondb " << command << ": " << message << "\n";
  return kExitUsage;
}

int ParseFlags(FlagParser* flags, const std::vector<std::string>& args) {
  std::string error;
  if (!flags->Parse(args, &error)) return UsageError(flags->command(), error);
  if (flags->help()) {
    std::cout << flags->Usage();
    return kExitOk;
  }
  return -1;
}

bool ParseIntFlag(const std::string& flag, const std::string& text,
                  long long min_value, long long max_value, long long* out,
                  std::string* error) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end == nullptr || *end != '\0' || errno == ERANGE) {
    *error = flag + ": '" + text + "' is not an integer";
    return false;
  }
  if (v < min_value || v > max_value) {
    *error = flag + ": " + text + " is out of range [" +
             std::to_string(min_value) + ", " + std::to_string(max_value) +
             "]";
    return false;
  }
  *out = v;
  return true;
}

bool ParseDoubleFlag(const std::string& flag, const std::string& text,
                     double min_value, double max_value, double* out,
                     std::string* error) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == nullptr || *end != '\0' || errno == ERANGE ||
      !std::isfinite(v)) {
    *error = flag + ": '" + text + "' is not a finite number";
    return false;
  }
  if (v < min_value || v > max_value) {
    std::ostringstream msg;
    msg << flag << ": " << text << " is out of range [" << min_value << ", "
        << max_value << "]";
    *error = msg.str();
    return false;
  }
  *out = v;
  return true;
}

namespace {
std::vector<std::string> SplitComma(const std::string& text) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t comma = text.find(',', start);
    parts.push_back(text.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return parts;
}
}  // namespace

bool ParseIntListFlag(const std::string& flag, const std::string& text,
                      std::vector<int>* out, std::string* error) {
  out->clear();
  const std::vector<std::string> parts = SplitComma(text);
  for (size_t i = 0; i < parts.size(); ++i) {
    long long v = 0;
    if (!ParseIntFlag(flag + " item " + std::to_string(i + 1), parts[i], 0,
                      2147483647LL, &v, error)) {
      return false;
    }
    out->push_back(static_cast<int>(v));
  }
  return true;
}

bool ParseNameListFlag(const std::string& flag, const std::string& text,
                       std::vector<std::string>* out, std::string* error) {
  out->clear();
  const std::vector<std::string> parts = SplitComma(text);
  for (size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].empty()) {
      *error = flag + ": item " + std::to_string(i + 1) + " is empty";
      return false;
    }
    out->push_back(parts[i]);
  }
  return true;
}

}  // namespace cli
}  // namespace motiondb
