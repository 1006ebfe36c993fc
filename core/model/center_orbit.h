// The orbit of a nonlinear center (paper eq. 9-10) as a function of phase,
// for evaluating satellites (internal to core/; see CenterKind in fit.h).
#ifndef MOTIONDB_CORE_MODEL_CENTER_ORBIT_H_
#define MOTIONDB_CORE_MODEL_CENTER_ORBIT_H_

#include <vector>

#include "core/base/status.h"
#include "core/model/fit.h"

namespace motiondb {

// One period of q'' + z sin q = 0 from q = 0, q' = p0, z =
// ControlForFrequency(2 pi freq_hz): fixed-step RK4 over the period, then
// cubic Hermite interpolation in phase. Deterministic: the same (p0,
// freq_hz) give the same bits.
class CenterOrbit {
 public:
  // InvalidArgument when the center cannot reach freq_hz with this p0.
  static Status Make(double p0, double freq_hz, CenterOrbit* orbit);
  // The normalised state (q / qmax, q' / p0) at `phase` cycles (any real;
  // phase 0 is q = 0 rising). For small p0 it tends to (sin, cos) of
  // 2 pi phase, the harmonic center's state.
  void StateAt(double phase, double* u, double* v) const;

 private:
  static constexpr int kSteps = 512;  // RK4 steps per period
  double z_ = 0.0;
  double period_ = 0.0;
  double qmax_ = 1.0;
  double p0_ = 1.0;
  std::vector<double> q_, p_;  // kSteps + 1 nodes over one period
};

// p0 candidates that give the slowest center (frequency `slowest_hz`)
// swing amplitudes of pi/2, 3 pi/4 and 0.9 pi: the further from the
// harmonic center, the more the orbit lingers at its turning points.
std::vector<double> CenterP0Candidates(double slowest_hz);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_CENTER_ORBIT_H_
