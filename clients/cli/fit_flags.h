// The fit flags of ingest, resegment and the offline fit: one set of flags
// with one set of defaults, so `fit FILE --out` previews what `ingest FILE`
// stores (CONTRACT.md).
#ifndef MOTIONDB_CLIENTS_CLI_FIT_FLAGS_H_
#define MOTIONDB_CLIENTS_CLI_FIT_FLAGS_H_

#include <string>

#include "clients/cli/command_line.h"
#include "core/model/fit.h"
#include "motiondb.pb.h"

namespace motiondb {
namespace cli {

// Values of the fit flags.
struct FitFlags {
  int oscillators = 0;
  int satellites = 0;
  std::string basis;
  std::string centers;
  std::string segments = "auto";
  CLI::Option* oscillators_option = nullptr;
  CLI::Option* satellites_option = nullptr;
  CLI::Option* basis_option = nullptr;
  CLI::Option* centers_option = nullptr;
};

// Adds --oscillators, --satellites, --basis, --centers and
// --segments none|auto|F1,... (default auto) to `app`.
void AddFitFlags(CLI::App* app, FitFlags* flags);

// ingest and resegment: the FitSettings sent to the server. False with a
// message naming the flag in *error on a bad value.
bool FitSettingsFromFlags(const FitFlags& flags, v1::FitSettings* fit,
                          std::string* error);

// The offline fit: sets the fields of *options the flags set, segmentation
// and size choice through SetSegmentation (core/model/fit.h) as the server
// does for FitSettingsFromFlags' settings. False with a message naming the
// flag in *error on a bad value.
bool FitOptionsFromFlags(const FitFlags& flags, FitOptions* options,
                         std::string* error);

}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_FIT_FLAGS_H_
