#pragma once
// Least squares over rows that arrive one at a time, in memory that does not grow with them: the
// triangular factor of the rows (blocked Householder QR of [R; next rows], so RᵀR = Σ z zᵀ
// without ever squaring the condition number), and the Newey–West "meat" of a fit's scores
// (robust_covariance.hpp) from moving sums.
#include <Eigen/Core>
#include <Eigen/QR>

namespace delta {

/// R (upper triangular, columns × columns) with RᵀR = AᵀA for the rows A added so far.
class TriangularFactor {
 public:
  explicit TriangularFactor(int columns = 0);
  int columns() const { return static_cast<int>(stack_.cols()); }
  /// Adds one row (`columns` numbers, any stride between them).
  template <class Row>
  void add(const Row& row) {
    stack_.row(columns() + pending_) = row;
    if (++pending_ == kPendingRows) compress();
  }
  /// Adds the rows of another factor (its R): the factor of both sets of rows.
  void merge(const Eigen::MatrixXd& r);
  /// R of every row added.
  Eigen::MatrixXd factor();

  static constexpr int kPendingRows = 512;  // rows collected before each QR

 private:
  void compress();
  Eigen::MatrixXd stack_;  // R on top, then the pending rows
  int pending_ = 0;
  Eigen::HouseholderQR<Eigen::MatrixXd> qr_;
};

/// S = Σ_{|l| <= L} (1 − |l|/(L+1)) Σ_k g_k g_{k+l}ᵀ of scores g_k added in order, exactly, in
/// O(L p) memory: the Bartlett kernel is a box convolved with itself, so
/// S = (1/(L+1)) Σ_t s_t s_tᵀ with s_t = Σ_{k=t−L}^{t} g_k over every t whose box holds a score.
/// Equal to robust_covariance.hpp's lag sums for L < n (the lag the fits use is < n/4).
class NeweyWestAccumulator {
 public:
  NeweyWestAccumulator(int parameters, long lag);
  void add(const Eigen::Ref<const Eigen::VectorXd>& score);
  long count() const { return count_; }
  /// S over the scores added (the boxes that run past the last score included).
  Eigen::MatrixXd meat() const;
  /// S0 = Σ_k g_k g_kᵀ, the lag-0 part.
  Eigen::MatrixXd white_meat() const { return white_.selfadjointView<Eigen::Lower>(); }

 private:
  void step(const Eigen::Ref<const Eigen::VectorXd>& entering, long leaving_slot);
  long lag_;
  Eigen::MatrixXd ring_;   // the last L+1 scores, column (k mod (L+1))
  Eigen::VectorXd sum_;    // s_t, the sum of the ring
  Eigen::MatrixXd outer_;  // Σ_t s_t s_tᵀ
  Eigen::MatrixXd white_;  // Σ_k g_k g_kᵀ, lower triangle
  long count_ = 0;
};

}  // namespace delta
