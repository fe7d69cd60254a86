// Trajectories: derivatives against central differences, the paper's Eq. 26, and the desired
// joint motion from the inverse geometric model (θ̇_d = J⁻¹Ẋ_d, θ̈_d = J⁻¹(Ẍ_d - J̇θ̇_d)).
#include "delta/sim/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "delta/errors.hpp"
#include "test_support.hpp"

namespace delta {
namespace {

using test::default_geometry;

// Checks velocity and acceleration of a trajectory, in both spaces, by central differences
// (h = 1e-5 s: truncation ~h² · third derivative, well under the 1e-6 tolerance here).
void expect_consistent_derivatives(const Trajectory& trajectory, double t0, double t1) {
  const Geometry geometry = default_geometry();
  const double h = 1e-5;
  for (double t = t0; t <= t1; t += (t1 - t0) / 37) {
    const DesiredMotion minus = trajectory.at(geometry, t - h);
    const DesiredMotion here = trajectory.at(geometry, t);
    const DesiredMotion plus = trajectory.at(geometry, t + h);
    EXPECT_LT(((plus.cartesian.position - minus.cartesian.position) / (2 * h) - here.cartesian.velocity).norm(), 1e-6) << "t = " << t;
    EXPECT_LT(((plus.cartesian.velocity - minus.cartesian.velocity) / (2 * h) - here.cartesian.acceleration).norm(), 1e-5) << "t = " << t;
    EXPECT_LT(((plus.joint.theta - minus.joint.theta) / (2 * h) - here.joint.dtheta).norm(), 1e-6) << "t = " << t;
    EXPECT_LT(((plus.joint.dtheta - minus.joint.dtheta) / (2 * h) - here.joint.ddtheta).norm(), 1e-4) << "t = " << t;
    EXPECT_LT((forward_kinematics(geometry, here.joint.theta) - here.cartesian.position).norm(), 1e-12);
  }
}

TEST(Trajectory, SinusoidIsThePapersEquation26) {
  const SinusoidTrajectory paper(Eigen::Vector3d(0.2, 0, 0), Eigen::Vector3d(0, 0.08, 0.08),
                                 Eigen::Vector3d(0, 0.5, 1), Eigen::Vector3d(0, 90, 0));
  for (double t : {0.0, 0.3, 1.7, 4.2}) {
    const CartesianSample s = paper.cartesian(t);
    EXPECT_NEAR(s.position.x(), 0.2, 1e-15);
    EXPECT_NEAR(s.position.y(), 0.08 * std::cos(M_PI * t), 1e-15);
    EXPECT_NEAR(s.position.z(), 0.08 * std::sin(2 * M_PI * t), 1e-15);
  }
  expect_consistent_derivatives(paper, 0.01, 2.0);
}

TEST(Trajectory, PointToPointIsMinimumJerkThroughThePoints) {
  const PointToPointTrajectory moves({Eigen::Vector3d(0.18, 0, 0), Eigen::Vector3d(0.2, 0.05, 0.02),
                                      Eigen::Vector3d(0.21, -0.04, -0.03)},
                                     {0.8, 1.2}, 0.5);
  EXPECT_LT((moves.cartesian(0.0).position - Eigen::Vector3d(0.18, 0, 0)).norm(), 1e-15);
  EXPECT_LT((moves.cartesian(1.3).position - Eigen::Vector3d(0.2, 0.05, 0.02)).norm(), 1e-12);
  EXPECT_LT(moves.cartesian(1.3).velocity.norm(), 1e-12);  // rest at each point
  EXPECT_LT((moves.cartesian(9.0).position - Eigen::Vector3d(0.21, -0.04, -0.03)).norm(), 1e-15);
  // Half way through a move: half the distance, peak speed 15/8 · distance / duration.
  const CartesianSample middle = moves.cartesian(0.5 + 0.4);
  EXPECT_LT((middle.position - Eigen::Vector3d(0.19, 0.025, 0.01)).norm(), 1e-12);
  EXPECT_NEAR(middle.velocity.norm(), 15.0 / 8 * Eigen::Vector3d(0.02, 0.05, 0.02).norm() / 0.8, 1e-12);
  expect_consistent_derivatives(moves, 0.51, 2.49);
}

TEST(Trajectory, SplineInterpolatesSamplesSmoothly) {
  std::vector<double> times;
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k <= 40; ++k) {
    const double t = 0.05 * k;
    times.push_back(t);
    points.emplace_back(0.2, 0.05 * std::sin(2 * t), 0.04 * std::cos(3 * t));
  }
  const SplineTrajectory spline(times, points, "samples.csv");
  for (int k = 0; k <= 40; ++k) EXPECT_LT((spline.cartesian(times[k]).position - points[k]).norm(), 1e-15);
  // Between samples it follows the sampled curve closely (h = 0.05 s, error ~ h⁴).
  EXPECT_NEAR(spline.cartesian(1.025).position.y(), 0.05 * std::sin(2.05), 1e-6);
  expect_consistent_derivatives(spline, 0.02, 1.98);
  EXPECT_THROW(spline.cartesian(2.5), InputError);  // outside the samples
}

TEST(Trajectory, FourierSeriesMatchesItsDefinition) {
  Eigen::MatrixXd a(3, 2), b(3, 2);
  a << 0.3, -0.1, 0.2, 0.05, -0.25, 0.1;
  b << 0.1, 0.02, -0.15, 0.1, 0.05, -0.05;
  const double period = 4.0, w = 2 * M_PI / period;
  const FourierTrajectory fourier(period, Eigen::Vector3d(0.3, 0.25, 0.2), a, b);
  const double t = 1.3;
  const JointSample s = fourier.joint(t);
  for (int i = 0; i < 3; ++i) {
    double theta = (i == 0 ? 0.3 : i == 1 ? 0.25 : 0.2);
    for (int l = 1; l <= 2; ++l) {
      theta += a(i, l - 1) / (l * w) * std::sin(l * w * t) - b(i, l - 1) / (l * w) * std::cos(l * w * t);
    }
    EXPECT_NEAR(s.theta[i], theta, 1e-15);
  }
  expect_consistent_derivatives(fourier, 0.0, 4.0);
}

}  // namespace
}  // namespace delta
