// Regularised linear least squares for the satellite weights W (internal).
#ifndef MOTIONDB_CORE_MODEL_LEAST_SQUARES_H_
#define MOTIONDB_CORE_MODEL_LEAST_SQUARES_H_

#include <vector>

#include <Eigen/Core>

namespace motiondb {

// phi^T phi, computed as a symmetric rank update.
Eigen::MatrixXd Gram(const Eigen::MatrixXd& phi);

// Solves (G + lambda * mean(diag G) * I') W = B, where I' leaves column 0
// (the constant term, which carries the mean pose) unpenalised. `added`,
// when given, receives the diagonal actually added to G.
Eigen::MatrixXd RidgeSolve(Eigen::MatrixXd g, const Eigen::MatrixXd& b,
                           double lambda, Eigen::VectorXd* added = nullptr);

// |Y - phi W|^2 for W = RidgeSolve(G, B, lambda), G = phi^T phi,
// B = phi^T Y, yy = |Y|^2, without phi or Y: (G + A) W = B gives
// |Y - phi W|^2 = yy - tr(W^T B) - tr(W^T A W). Clamped at 0.
double RidgeResidual(const Eigen::MatrixXd& g, const Eigen::MatrixXd& b, double yy,
                     double lambda);

// W (phi.cols() x x.cols()) for every column of x against phi. Columns
// with data in every row share one factorisation; a column with NaN rows
// is solved alone without them; an all-NaN column gets zero weights.
Eigen::MatrixXd SolveWeights(const Eigen::MatrixXd& phi,
                             const Eigen::MatrixXd& x, double lambda);
// The same with gram = phi^T phi already computed.
Eigen::MatrixXd SolveWeights(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gram,
                             const Eigen::MatrixXd& x, double lambda);

// Indices of the columns of x that have no NaN.
std::vector<int> CompleteColumnIndices(const Eigen::MatrixXd& x);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_LEAST_SQUARES_H_
