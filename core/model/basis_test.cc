#include "core/model/basis.h"

#include <vector>

#include <gtest/gtest.h>

#include "core/model/least_squares.h"

namespace motiondb {
namespace {

// FactorGram (pairwise factor products) against the rank update of phi.
void ExpectFactorGramMatchesPhi(BasisKind kind, int oscillators, int per_axis) {
  BasisSpec spec;
  spec.kind = kind;
  spec.oscillators = oscillators;
  spec.per_axis = per_axis;
  spec.sharpness = 2.0;
  const std::vector<double> freqs = {0.7, 1.3, 2.9};
  Eigen::VectorXd t(240);
  for (int r = 0; r < t.size(); ++r) t(r) = r / 30.0;
  std::vector<Eigen::MatrixXd> factors(oscillators);
  std::vector<const Eigen::MatrixXd*> pointers;
  for (int i = 0; i < oscillators; ++i) {
    AxisFactor(spec, freqs[i], t, &factors[i]);
    pointers.push_back(&factors[i]);
  }
  Eigen::MatrixXd phi, gram;
  CombineFactors(spec, pointers, &phi);
  FactorGram(spec, pointers, phi, &gram);
  const Eigen::MatrixXd expected = Gram(phi);
  ASSERT_EQ(gram.rows(), expected.rows());
  EXPECT_LE((gram - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff())
      << BasisKindName(kind) << " " << oscillators << " x " << per_axis;
}

TEST(BasisTest, FactorGramEqualsPhiTransposePhi) {
  for (BasisKind kind : {BasisKind::kTorus, BasisKind::kHarmonic}) {
    ExpectFactorGramMatchesPhi(kind, 2, 5);
    ExpectFactorGramMatchesPhi(kind, 3, 3);
    ExpectFactorGramMatchesPhi(kind, 3, 5);
  }
}

}  // namespace
}  // namespace motiondb
