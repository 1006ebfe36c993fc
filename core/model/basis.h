// Satellite basis functions Phi_j of the oscillator states (internal to
// core/; the public model is in core/model/fit.h).
#ifndef MOTIONDB_CORE_MODEL_BASIS_H_
#define MOTIONDB_CORE_MODEL_BASIS_H_

#include <vector>

#include <Eigen/Core>

#include "core/model/fit.h"

namespace motiondb {

// Number of satellites of `spec` (constant term excluded): per_axis^n for
// the grid bases; per_axis^n - 1 for harmonic and polynomial, whose
// all-zero-order product would duplicate the constant term.
int BasisSatellites(const BasisSpec& spec);

// Phase of oscillator i at time t: theta_i = 2 pi f_i t. The harmonic
// center q'' + w^2 q = 0 with q(0) = 0 has the normalised state
// (q, q'/w) = (sin theta, cos theta).
//
// Fills phi (t.size() x (1 + satellites)); column 0 is the constant 1,
// then the product grid with oscillator 0 as the slowest-varying index.
//  torus:      prod_i exp(b (cos(theta_i - 2 pi j_i / m) - 1)), i.e. a
//              Gaussian RBF on the full oscillator state on the unit circle
//  paper:      prod_i exp(-b^2 (sin theta_i - c_j)^2 / 2), c_j on [-1, 1]
//              (the paper's eq. 4-5 with the Euclidean norm)
//  harmonic:   prod_i cos(b j_i sin theta_i), j_i = 0..m-1 (eq. 3)
//  polynomial: prod_i (sin theta_i)^j_i, j_i = 0..m-1 (eq. 6)
//
// Nonlinear centers (spec.centers, fit.h) replace (sin theta, cos theta) by
// the orbit's normalised state (core/model/center_orbit.h) at phase
// f_i t cycles; the torus bumps are then Gaussian RBFs on that state
// centred on the orbit's states at phases j / m.
void EvaluateBasis(const BasisSpec& spec, const std::vector<double>& freqs_hz,
                   const Eigen::VectorXd& t, Eigen::MatrixXd* phi);

// The same basis at given phases instead of times, for motions whose
// frequencies change along the way: phases_cycles and freqs_hz are rows x
// oscillators; row r, column i is oscillator i's phase (cycles) and the
// frequency that sets its orbit (nonlinear centers only; harmonic centers
// ignore it). With phases = f * t it equals EvaluateBasis(spec, f, t) up to
// rounding (harmonic) or exactly (nonlinear). A nonlinear orbit is built
// once per distinct frequency of a column.
void EvaluateBasisAtPhases(const BasisSpec& spec, const Eigen::MatrixXd& phases_cycles,
                           const Eigen::MatrixXd& freqs_hz, Eigen::MatrixXd* phi);

// EvaluateBasis in two steps, so that a search can reuse one oscillator's
// factor across the frequency vectors it scores: the factor of one
// oscillator at `freq_hz` (t.size() x per_axis), and phi from the factors
// of every oscillator in order.
void AxisFactor(const BasisSpec& spec, double freq_hz, const Eigen::VectorXd& t,
                Eigen::MatrixXd* out);
void CombineFactors(const BasisSpec& spec, const std::vector<const Eigen::MatrixXd*>& factors,
                    Eigen::MatrixXd* phi);

// phi^T phi for phi = CombineFactors(spec, factors) (`phi` itself, which
// is used for n = 1 and 4). With two oscillators it comes from the factors'
// pairwise column products, H = P0^T P1 over pairs a <= c: ~0.6x the
// multiplications of the rank update and none of phi; with three from
// H = (P0 x P1)^T P2 (columnwise products of P0's and P1's columns). `pair_products`,
// when given (one per factor, FactorPairProducts), saves recomputing them.
void FactorGram(const BasisSpec& spec, const std::vector<const Eigen::MatrixXd*>& factors,
                const Eigen::MatrixXd& phi, Eigen::MatrixXd* gram,
                const std::vector<const Eigen::MatrixXd*>& pair_products = {});
// A factor's pairwise column products f(:, a) .* f(:, c), a <= c, as
// FactorGram uses them (a search can keep them with the factor).
Eigen::MatrixXd FactorPairProducts(const Eigen::MatrixXd& factor);

// EvaluateBasis, also returning phi^T phi (FactorGram).
void EvaluateBasisGram(const BasisSpec& spec, const std::vector<double>& freqs_hz,
                       const Eigen::VectorXd& t, Eigen::MatrixXd* phi, Eigen::MatrixXd* gram);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_BASIS_H_
