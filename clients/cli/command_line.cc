#include "clients/cli/command_line.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <sstream>

namespace motiondb {
namespace cli {

namespace {

// --help: the synopsis line first (tests and scripts look for
// "usage: motiondb COMMAND"), then the summary and CLI11's option list.
class UsageFormatter : public CLI::Formatter {
 public:
  explicit UsageFormatter(std::string synopsis)
      : synopsis_(std::move(synopsis)) {}

  std::string make_help(const CLI::App* app, std::string,
                        CLI::AppFormatMode mode) const override {
    return "usage: motiondb " + synopsis_ + "\n\n" + app->get_description() +
           "\n" + make_positionals(app) + make_groups(app, mode);
  }

 private:
  std::string synopsis_;
};

std::string FormatNumber(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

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

bool ParseInt(const std::string& text, long long min_value,
              long long max_value, long long* out, std::string* error) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end == nullptr || *end != '\0' || errno == ERANGE) {
    *error = "'" + text + "' is not an integer";
    return false;
  }
  if (v < min_value || v > max_value) {
    *error = text + " is out of range [" + std::to_string(min_value) + ", " +
             std::to_string(max_value) + "]";
    return false;
  }
  *out = v;
  return true;
}

bool ParseNumber(const std::string& text, double min_value, double max_value,
                 double* out, std::string* error) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == nullptr || *end != '\0' || errno == ERANGE ||
      !std::isfinite(v)) {
    *error = "'" + text + "' is not a finite number";
    return false;
  }
  if (v < min_value || v > max_value) {
    *error = text + " is out of range [" + FormatNumber(min_value) + ", " +
             FormatNumber(max_value) + "]";
    return false;
  }
  *out = v;
  return true;
}

}  // namespace

void SetUpCommand(CLI::App* app, const std::string& command,
                  const std::string& synopsis, const std::string& summary) {
  app->name(command);
  app->description(summary);
  app->formatter(std::make_shared<UsageFormatter>(synopsis));
  app->option_defaults()->multi_option_policy(
      CLI::MultiOptionPolicy::TakeLast);
}

int ParseCommand(CLI::App* app, const std::vector<std::string>& args) {
  // CLI11 consumes the vector from the back.
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app->parse(reversed);
  } catch (const CLI::CallForHelp&) {
    std::cout << app->help();
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    return UsageError(app->get_name(),
                      std::string(e.what()) + "; see 'motiondb " +
                          app->get_name() + " --help'");
  }
  return -1;
}

int UsageError(const std::string& command, const std::string& message) {
  std::cerr << "motiondb " << command << ": " << message << "\n";
  return kExitUsage;
}

CLI::Validator IntRange(long long min_value, long long max_value) {
  return CLI::Validator(
      [min_value, max_value](std::string& text) {
        long long v = 0;
        std::string error;
        if (!ParseInt(text, min_value, max_value, &v, &error)) return error;
        text = std::to_string(v);  // CLI11 would read "010" as octal
        return std::string();
      },
      "");
}

CLI::Validator NumberRange(double min_value, double max_value) {
  return CLI::Validator(
      [min_value, max_value](std::string& text) {
        double v = 0;
        std::string error;
        if (!ParseNumber(text, min_value, max_value, &v, &error)) return error;
        // Exact hexadecimal text: CLI11 reads long double, then rounds.
        char buf[64];
        std::snprintf(buf, sizeof(buf), "%a", v);
        text = buf;
        return std::string();
      },
      "");
}

bool ParseIntValue(const std::string& flag, const std::string& text,
                   long long min_value, long long max_value, long long* out,
                   std::string* error) {
  if (ParseInt(text, min_value, max_value, out, error)) return true;
  *error = flag + ": " + *error;
  return false;
}

bool ParseNumberValue(const std::string& flag, const std::string& text,
                      double min_value, double max_value, double* out,
                      std::string* error) {
  if (ParseNumber(text, min_value, max_value, out, error)) return true;
  *error = flag + ": " + *error;
  return false;
}

bool ParseIntList(const std::string& flag, const std::string& text,
                  std::vector<int>* out, std::string* error) {
  out->clear();
  const std::vector<std::string> parts = SplitComma(text);
  for (size_t i = 0; i < parts.size(); ++i) {
    long long v = 0;
    if (!ParseIntValue(flag + " item " + std::to_string(i + 1), parts[i], 0,
                       2147483647LL, &v, error)) {
      return false;
    }
    out->push_back(static_cast<int>(v));
  }
  return true;
}

bool ParseNameList(const std::string& flag, const std::string& text,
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
