// The switching module (paper eq. 14-15, Lemma 1): a distar network of a
// center z and m satellites w_i,
//   dw_i/dt = sigma(b_i z - h_i) - w_i / kappa,
//   dz/dt   = sigma(sum_j a_j w_j / kappa - h) - xi * lambda * z,
// whose stable rest points z_1 < ... < z_m select which stored motion the
// generator plays. A pulse on z moves it from one basin to the next.
#ifndef MOTIONDB_CORE_MODEL_SWITCHING_H_
#define MOTIONDB_CORE_MODEL_SWITCHING_H_

#include <vector>

#include <Eigen/Core>

#include "core/model/fit.h"
#include "core/base/status.h"

namespace motiondb {

struct SwitchingModule {
  std::vector<double> a, b, h_sat;  // a_j, b_i, h_i (m each)
  double h = 0.0;
  double kappa = 0.1;
  double xi = 1.0;
  double lambda = 1.0;
  int m() const { return static_cast<int>(a.size()); }
};

// Parameters with m stable rest points z_j = j - 1/2 + beta, one in each
// interval (j - 1 + beta, j + beta) of Lemma 1 (beta in (0, 1)): the
// satellites form a staircase sum_j a_j sigma(b (z - c_j)) with steps at
// c_j = j + beta, and the levels are chosen so the line xi*lambda*z crosses
// each plateau once, downwards. `steepness` is b (larger: sharper steps).
Status DesignSwitchingModule(int m, double beta, double kappa, double steepness,
                             SwitchingModule* module);

// Right-hand side of eq. (14)-(15) for the state (w_1..w_m, z).
Eigen::VectorXd SwitchingDerivative(const SwitchingModule& s,
                                    const Eigen::VectorXd& state,
                                    double z_input);

// Rest points of the reduced system (w at its equilibrium
// kappa*sigma(b_i z - h_i)) in [z_lo, z_hi], with stability from the sign
// change of dz/dt (stable where it crosses from + to -).
struct RestPoint {
  double z = 0.0;
  bool stable = false;
};
std::vector<RestPoint> SwitchingRestPoints(const SwitchingModule& s,
                                           double z_lo, double z_hi);

// RK4 of the full module from `state` for `steps` steps of `dt`, with an
// external input u(t) added to dz/dt (a pulse switches basins). Returns z
// at every step (steps + 1 values); `state` holds the final state.
std::vector<double> SimulateSwitching(const SwitchingModule& s,
                                      Eigen::VectorXd* state, double dt,
                                      int steps,
                                      const std::vector<double>& input);

// A generator driven by z: primitives[j] is played around rest point
// rest_z[j]; between rest points frequencies and weights blend smoothly,
// and each oscillator's phase integrates its current frequency, so the
// output is continuous however z moves. Every primitive must have the
// same basis spec and point count, and should be periodic (e.g. fitted with
// one oscillator): after a switch its network is entered at whatever phase
// the oscillators have, so it must have been trained on all of them. Fills positions (z.size() x 3P).
Status GenerateSwitchedMotion(const std::vector<SegmentModel>& primitives,
                              const std::vector<double>& rest_z,
                              const std::vector<double>& z, double dt,
                              Eigen::MatrixXd* positions);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_SWITCHING_H_
