// Flag parsing shared by the benchmarks: CLI11 with the bench's exit codes.
#ifndef MOTIONDB_BENCH_BENCH_FLAGS_H_
#define MOTIONDB_BENCH_BENCH_FLAGS_H_

#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

namespace motiondb {
namespace bench {

// A CLI11 app whose --help shows each option's default.
inline void ShowDefaults(CLI::App* app) { app->option_defaults()->always_capture_default(); }

// Numeric bounds for ->check(), with short messages (CLI11's own number
// validators print the whole range of a double).
inline CLI::Validator NumberCheck(double bound, bool inclusive) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", bound);
  const std::string want = std::string(inclusive ? ">= " : "> ") + text;
  return CLI::Validator(
      [bound, inclusive, want](std::string& value) {
        double x = 0;
        if (!CLI::detail::lexical_cast(value, x)) return "not a number: " + value;
        return (inclusive ? x >= bound : x > bound) ? std::string()
                                                    : "must be " + want + ", got " + value;
      },
      want);
}
inline CLI::Validator AtLeast(double bound) { return NumberCheck(bound, true); }
inline CLI::Validator Above(double bound) { return NumberCheck(bound, false); }

// Parses argv into `app`. Returns -1 when the bench should run, else the
// exit status: 0 after printing --help, 2 after a bad flag (one stderr line
// naming it). Checks that need several flags belong in app->callback(),
// throwing CLI::ValidationError.
inline int ParseBenchFlags(CLI::App* app, int argc, char** argv) {
  try {
    app->parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::fputs(app->help().c_str(), stdout);
    return 0;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s (see --help)\n", app->get_name().c_str(), e.what());
    return 2;
  }
  return -1;
}

}  // namespace bench
}  // namespace motiondb

#endif  // MOTIONDB_BENCH_BENCH_FLAGS_H_
