#pragma once
// Desired motions (docs/model.md §3). Cartesian trajectories give X_d(t) and its derivatives in W; the
// desired joint motion follows from the inverse geometric model:
//   θ_d = IK(X_d),  θ̇_d = J⁻¹ Ẋ_d,  θ̈_d = J⁻¹ (Ẍ_d - J̇ θ̇_d)   (kinematics.hpp: joint_rates).
// Joint-space trajectories (fourier) give θ_d directly and X_d = FK(θ_d).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "delta/model/geometry.hpp"
#include "delta/model/kinematics.hpp"

namespace delta {

struct CartesianSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // X_d [m], W
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // Ẋ_d [m/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // Ẍ_d [m/s²]
};

struct JointSample {
  Eigen::Vector3d theta = Eigen::Vector3d::Zero();    // θ_d [rad]
  Eigen::Vector3d dtheta = Eigen::Vector3d::Zero();   // θ̇_d [rad/s]
  Eigen::Vector3d ddtheta = Eigen::Vector3d::Zero();  // θ̈_d [rad/s²]
};

/// The desired motion at one instant, in both spaces. `chain`, the chain at (θ_d, θ̇_d), is there
/// when the trajectory computed it anyway (a joint-space one); a Cartesian trajectory gets the joint
/// rates without it, and whoever needs it evaluates it (the feedforward controller).
struct DesiredMotion {
  CartesianSample cartesian;
  JointSample joint;
  std::optional<ChainState> chain;
};

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  /// Desired motion at t [s]. Throws KinematicError when the target is unreachable or singular.
  virtual DesiredMotion at(const Geometry& geometry, double t) const = 0;
  /// Only the Cartesian part of at(geometry, t) (cheaper for a Cartesian trajectory: no IK).
  virtual CartesianSample cartesian_at(const Geometry& geometry, double t) const { return at(geometry, t).cartesian; }
};

/// A trajectory defined in Cartesian space; `at` maps it through the inverse geometric model.
class CartesianTrajectory : public Trajectory {
 public:
  virtual CartesianSample cartesian(double t) const = 0;
  DesiredMotion at(const Geometry& geometry, double t) const final;
  CartesianSample cartesian_at(const Geometry& /*geometry*/, double t) const final { return cartesian(t); }
};

/// X_k(t) = center_k + amplitude_k sin(2π f_k t + phase_k). Paper Eq. 26: center (0.2, 0, 0),
/// amplitude (0, 0.08, 0.08), frequency (0, 0.5, 1) Hz, phase (0, 90, 0) deg.
class SinusoidTrajectory final : public CartesianTrajectory {
 public:
  SinusoidTrajectory(const Eigen::Vector3d& center_m, const Eigen::Vector3d& amplitude_m,
                     const Eigen::Vector3d& frequency_hz, const Eigen::Vector3d& phase_deg);
  CartesianSample cartesian(double t) const override;

 private:
  Eigen::Vector3d center_, amplitude_, angular_frequency_, phase_rad_;
};

/// A swept sine along one vector, for what the hand does in a transparency test (docs/haptics.md):
///   X(t) = center + amplitude · w(t) sin φ(t),  φ̇(t) = 2π f(t),
/// f(t) going from start_hz to end_hz over sweep_time_s (logarithmically, or linearly) and then
/// staying at end_hz; w(t) = ½ (1 − cos(π t / ramp_time_s)) for t < ramp_time_s, else 1, so that the
/// motion starts from rest without a jump in velocity. start_hz = end_hz is a steady sine.
class ChirpTrajectory final : public CartesianTrajectory {
 public:
  ChirpTrajectory(const Eigen::Vector3d& center_m, const Eigen::Vector3d& amplitude_m, double start_hz, double end_hz,
                  double sweep_time_s, double ramp_time_s, bool logarithmic);
  CartesianSample cartesian(double t) const override;
  /// The instantaneous frequency f(t) [Hz].
  double frequency_hz(double t) const;

 private:
  Eigen::Vector3d center_, amplitude_;
  double start_hz_, end_hz_, sweep_time_s_, ramp_time_s_;
  bool logarithmic_;
};

/// Minimum-jerk (quintic, rest to rest) moves through points; segment k lasts durations[k] [s]
/// and starts at `start_time` + the sum of the earlier ones. Holds the first point before the
/// start and the last one after the end.
class PointToPointTrajectory final : public CartesianTrajectory {
 public:
  PointToPointTrajectory(std::vector<Eigen::Vector3d> points, std::vector<double> durations_s,
                         double start_time_s);
  CartesianSample cartesian(double t) const override;

 private:
  std::vector<Eigen::Vector3d> points_;
  std::vector<double> start_times_;  // segment k starts at start_times_[k]; one extra at the end
};

/// Natural cubic spline through samples (t, x, y, z): position, velocity and acceleration are
/// continuous. Outside [t_first, t_last] it throws InputError (the run must stay inside).
class SplineTrajectory final : public CartesianTrajectory {
 public:
  /// times strictly increasing, at least 2 samples; `source` names the file for errors.
  SplineTrajectory(std::vector<double> times_s, std::vector<Eigen::Vector3d> positions_m,
                   std::string source);
  CartesianSample cartesian(double t) const override;
  double first_time() const { return times_.front(); }
  double last_time() const { return times_.back(); }

 private:
  std::vector<double> times_;
  std::vector<Eigen::Vector3d> positions_;
  std::vector<Eigen::Vector3d> second_derivatives_;  // spline moments at the knots
  std::string source_;
};

/// Joint-space finite Fourier series (Swevers et al.), docs/model.md §3:
///   θ_i(t) = q0_i + Σ_l [a_il/(lω) sin(lωt) - b_il/(lω) cos(lωt)],  ω = 2π/period.
class FourierTrajectory final : public Trajectory {
 public:
  /// a, b: 3 rows × H harmonics [rad/s]; q0 [rad]; period [s].
  FourierTrajectory(double period_s, const Eigen::Vector3d& q0_rad, Eigen::MatrixXd a,
                    Eigen::MatrixXd b);
  JointSample joint(double t) const;
  DesiredMotion at(const Geometry& geometry, double t) const override;

 private:
  double angular_frequency_;
  Eigen::Vector3d q0_;
  Eigen::MatrixXd a_, b_;
};

}  // namespace delta
