#include "delta/identify/streaming_least_squares.hpp"

namespace delta {

TriangularFactor::TriangularFactor(int columns) : stack_(Eigen::MatrixXd::Zero(columns + kPendingRows, columns)) {}

void TriangularFactor::compress() {
  const int c = columns();
  if (pending_ == 0) return;
  qr_.compute(stack_.topRows(c + pending_));
  stack_.topRows(c) = qr_.matrixQR().topRows(c).triangularView<Eigen::Upper>();
  pending_ = 0;
}

void TriangularFactor::merge(const Eigen::MatrixXd& r) {
  for (Eigen::Index i = 0; i < r.rows(); ++i) add(r.row(i));
}

Eigen::MatrixXd TriangularFactor::factor() {
  compress();
  return stack_.topRows(columns());
}

NeweyWestAccumulator::NeweyWestAccumulator(int parameters, long lag)
    : lag_(lag), ring_(Eigen::MatrixXd::Zero(parameters, lag + 1)), sum_(Eigen::VectorXd::Zero(parameters)),
      outer_(Eigen::MatrixXd::Zero(parameters, parameters)), white_(Eigen::MatrixXd::Zero(parameters, parameters)) {}

void NeweyWestAccumulator::step(const Eigen::Ref<const Eigen::VectorXd>& entering, long slot) {
  const Eigen::Index p = sum_.size();
  double* column = ring_.col(slot).data();
  double* sum = sum_.data();
  for (Eigen::Index i = 0; i < p; ++i) {
    sum[i] += entering[i] - column[i];
    column[i] = entering[i];
  }
  // The box sum afresh every L+1 steps, so that rounding does not accumulate over a long log.
  if (slot == lag_) sum_ = ring_.rowwise().sum();
  // Lower triangle of Σ s sᵀ.
  for (Eigen::Index j = 0; j < p; ++j) {
    double* out = outer_.col(j).data();
    const double sj = sum[j];
    for (Eigen::Index i = j; i < p; ++i) out[i] += sum[i] * sj;
  }
}

void NeweyWestAccumulator::add(const Eigen::Ref<const Eigen::VectorXd>& score) {
  for (Eigen::Index j = 0; j < score.size(); ++j) {
    for (Eigen::Index i = j; i < score.size(); ++i) white_(i, j) += score[i] * score[j];
  }
  step(score, count_ % (lag_ + 1));
  ++count_;
}

Eigen::MatrixXd NeweyWestAccumulator::meat() const {
  NeweyWestAccumulator tail = *this;
  // The boxes that start before the last score and run past it.
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(sum_.size());
  for (long k = count_; k < count_ + lag_; ++k) tail.step(zero, k % (lag_ + 1));
  Eigen::MatrixXd s = tail.outer_.selfadjointView<Eigen::Lower>();
  return s / static_cast<double>(lag_ + 1);
}

}  // namespace delta
