#include "clients/cli/fit_flags.h"

#include <vector>

namespace motiondb {
namespace cli {

namespace {

// The fit flags checked; both conversions start from this.
struct CheckedFitFlags {
  bool has_basis = false;
  BasisKind basis = BasisKind::kTorus;
  bool has_centers = false;
  CenterKind centers = CenterKind::kHarmonic;
  SegmentsMode segments = SegmentsMode::kAuto;
  std::vector<int> cuts;
  bool size_given = false;  // --oscillators or --satellites
};

bool CheckFitFlags(const FitFlags& flags, CheckedFitFlags* out,
                   std::string* error) {
  out->size_given = flags.oscillators_option->count() > 0 ||
                    flags.satellites_option->count() > 0;
  out->has_basis = flags.basis_option->count() > 0;
  if (out->has_basis && !ParseBasisKind(flags.basis, &out->basis)) {
    *error = "--basis: unknown basis '" + flags.basis +
             "' (expected paper, torus, harmonic or polynomial)";
    return false;
  }
  out->has_centers = flags.centers_option->count() > 0;
  if (out->has_centers && !ParseCenterKind(flags.centers, &out->centers)) {
    *error = "--centers: unknown centers '" + flags.centers +
             "' (expected harmonic or nonlinear)";
    return false;
  }
  if (flags.segments == "auto") {
    out->segments = SegmentsMode::kAuto;
  } else if (flags.segments == "none") {
    out->segments = SegmentsMode::kNone;
  } else {
    out->segments = SegmentsMode::kCuts;
    if (!ParseIntList("--segments", flags.segments, &out->cuts, error)) {
      return false;
    }
  }
  return true;
}

}  // namespace

void AddFitFlags(CLI::App* app, FitFlags* flags) {
  flags->oscillators_option =
      app->add_option("--oscillators", flags->oscillators,
                      "oscillator centers per segment (default 2; AICc's "
                      "choice under --segments auto without a size flag)")
          ->type_name("N")
          ->transform(IntRange(1, 16));
  flags->satellites_option =
      app->add_option("--satellites", flags->satellites,
                      "satellites per segment (default 100; AICc's choice "
                      "under --segments auto without a size flag)")
          ->type_name("M")
          ->transform(IntRange(1, 1000000));
  flags->basis_option =
      app->add_option("--basis", flags->basis,
                      "paper|torus|harmonic|polynomial (default torus)")
          ->type_name("KIND");
  flags->centers_option =
      app->add_option("--centers", flags->centers,
                      "oscillator centers: harmonic (default) or nonlinear "
                      "(pendulums, paper eq. 9-10)")
          ->type_name("KIND");
  app->add_option("--segments", flags->segments,
                  "auto (default): cut where the motion changes, each "
                  "segment sized by AICc unless --oscillators/--satellites "
                  "is given; none: one segment; F1,...: interior cut frames")
      ->type_name("none|auto|F1,...");
}

bool FitSettingsFromFlags(const FitFlags& flags, v1::FitSettings* fit,
                          std::string* error) {
  CheckedFitFlags checked;
  if (!CheckFitFlags(flags, &checked, error)) return false;
  if (flags.oscillators_option->count() > 0) {
    fit->set_oscillators(flags.oscillators);
  }
  if (flags.satellites_option->count() > 0) {
    fit->set_satellites(flags.satellites);
  }
  if (checked.has_basis) fit->set_basis(BasisKindName(checked.basis));
  if (checked.has_centers) fit->set_centers(CenterKindName(checked.centers));
  switch (checked.segments) {
    case SegmentsMode::kAuto: fit->set_segments("auto"); break;
    case SegmentsMode::kNone: fit->set_segments("none"); break;
    case SegmentsMode::kCuts:
      for (int c : checked.cuts) fit->add_cuts(c);
      fit->set_segments("cuts");
      break;
  }
  return true;
}

bool FitOptionsFromFlags(const FitFlags& flags, FitOptions* options,
                         std::string* error) {
  CheckedFitFlags checked;
  if (!CheckFitFlags(flags, &checked, error)) return false;
  if (flags.oscillators_option->count() > 0) {
    options->oscillators = flags.oscillators;
  }
  if (flags.satellites_option->count() > 0) {
    options->satellites = flags.satellites;
  }
  if (checked.has_basis) options->basis = checked.basis;
  if (checked.has_centers) options->centers = checked.centers;
  SetSegmentation(checked.segments, checked.cuts, checked.size_given, options);
  return true;
}

}  // namespace cli
}  // namespace motiondb
