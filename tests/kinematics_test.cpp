#include "delta/model/kinematics.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "delta/errors.hpp"
#include "test_support.hpp"

namespace delta {
namespace {

using test::default_geometry;
using test::workspace_grid;

TEST(Kinematics, HomePoseIsThePapersPoint) {
  const Geometry geometry = default_geometry();
  const Eigen::Vector3d home = forward_kinematics(geometry, Eigen::Vector3d::Zero());
  // Paper §V: θ = 0 ↔ P = (0.164, 0, 0) m. L was chosen for this to 1e-6 m.
  EXPECT_NEAR(home.x(), 0.164, 1e-5);
  EXPECT_NEAR(home.y(), 0.0, 1e-12);
  EXPECT_NEAR(home.z(), 0.0, 1e-12);
  const Eigen::Vector3d theta = inverse_kinematics(geometry, Eigen::Vector3d(0.164, 0, 0));
  EXPECT_LT(theta.cwiseAbs().maxCoeff(), 1e-4);
}

TEST(Kinematics, ForwardOfInverseIsIdentityOverTheWorkspace) {
  const Geometry geometry = default_geometry();
  for (const Eigen::Vector3d& p : workspace_grid()) {
    const Eigen::Vector3d theta = inverse_kinematics(geometry, p);
    const Eigen::Vector3d back = forward_kinematics(geometry, theta);
    EXPECT_LT((back - p).norm(), 1e-12) << "P = " << p.transpose();
    // Constraint residual |C_i - B_i| - L at the solution.
    for (int arm = 0; arm < 3; ++arm) {
      const Eigen::Vector3d c = p + geometry.platform_radius * geometry.radial[arm];
      EXPECT_NEAR((c - arm_tip(geometry, arm, theta[arm])).norm(), geometry.rod_length, 1e-12);
    }
  }
}

TEST(Kinematics, JacobianMatchesCentralDifferencesOfForwardKinematics) {
  const Geometry geometry = default_geometry();
  const double h = 1e-6;  // central differences: truncation O(h²) ~ 1e-12, rounding ~ 1e-16/h
  for (const Eigen::Vector3d& p : workspace_grid()) {
    const Eigen::Vector3d theta = inverse_kinematics(geometry, p);
    const Eigen::Matrix3d jacobian_analytic = jacobian(geometry, theta);
    Eigen::Matrix3d numeric;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d step = h * Eigen::Vector3d::Unit(k);
      numeric.col(k) = (forward_kinematics(geometry, theta + step) -
                        forward_kinematics(geometry, theta - step)) / (2 * h);
    }
    EXPECT_LT((jacobian_analytic - numeric).cwiseAbs().maxCoeff(), 1e-8) << "P = " << p.transpose();
  }
}

TEST(Kinematics, JacobianDerivativeMatchesCentralDifferencesAlongMotion) {
  const Geometry geometry = default_geometry();
  const double h = 1e-6;
  for (const Eigen::Vector3d& p : workspace_grid()) {
    const Eigen::Vector3d theta = inverse_kinematics(geometry, p);
    const Eigen::Vector3d rate = test::test_rate(p);
    const Eigen::Matrix3d analytic = jacobian_derivative(geometry, theta, rate);
    const Eigen::Matrix3d numeric =
        (jacobian(geometry, theta + h * rate) - jacobian(geometry, theta - h * rate)) / (2 * h);
    EXPECT_LT((analytic - numeric).cwiseAbs().maxCoeff(), 1e-7) << "P = " << p.transpose();
    // The vector J̇ θ̇ the dynamics uses agrees with the matrix.
    const ChainState chain = evaluate_chain(geometry, theta, rate);
    EXPECT_LT((chain.jacobian_dot_dtheta - analytic * rate).norm(), 1e-12);
  }
}

TEST(Kinematics, JointVelocityInvertsTheJacobian) {
  const Geometry geometry = default_geometry();
  for (const Eigen::Vector3d& p : workspace_grid()) {
    const ChainState chain = evaluate_chain(geometry, inverse_kinematics(geometry, p));
    const Eigen::Vector3d cartesian(0.1, -0.2, 0.3);
    EXPECT_LT((chain.jacobian * joint_velocity(chain, cartesian) - cartesian).norm(), 1e-12);
  }
}

TEST(Kinematics, OutOfWorkspaceTargetIsAnErrorNotNaN) {
  const Geometry geometry = default_geometry();
  try {
    inverse_kinematics(geometry, Eigen::Vector3d(0.6, 0, 0));
    FAIL() << "expected KinematicError";
  } catch (const KinematicError& error) {
    EXPECT_EQ(error.kind(), KinematicError::Kind::out_of_workspace);
    EXPECT_NE(std::string(error.what()).find("out of reach"), std::string::npos);
  }
  // Rods shorter than the distance from the sphere centres' circle to its axis cannot close.
  GeometryParameters short_rods;
  short_rods.rod_length = 0.05;
  try {
    forward_kinematics(make_geometry(short_rods), Eigen::Vector3d::Zero());
    FAIL() << "expected KinematicError";
  } catch (const KinematicError& error) {
    EXPECT_EQ(error.kind(), KinematicError::Kind::out_of_workspace);
  }
}

TEST(Kinematics, SingularitiesAreReportedWithTheirKind) {
  const Geometry geometry = default_geometry();
  // Serial: on the boundary of arm 1's reach, where the rod is aligned with the arm.
  // Walk outward along +x from home until IK fails, then step back a hair.
  double x = 0.164;
  while (true) {
    try {
      inverse_kinematics(geometry, Eigen::Vector3d(x + 1e-3, 0, 0));
      x += 1e-3;
    } catch (const KinematicError&) {
      break;
    }
  }
  double lo = x, hi = x + 1e-3;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    try {
      inverse_kinematics(geometry, Eigen::Vector3d(mid, 0, 0));
      lo = mid;
    } catch (const KinematicError&) {
      hi = mid;
    }
  }
  const Eigen::Vector3d edge_theta = inverse_kinematics(geometry, Eigen::Vector3d(lo, 0, 0));
  try {
    evaluate_chain(geometry, edge_theta);
    FAIL() << "expected a serial singularity at the edge of the workspace";
  } catch (const KinematicError& error) {
    EXPECT_EQ(error.kind(), KinematicError::Kind::serial_singularity) << error.what();
  }
}

TEST(Kinematics, PapersTrajectoryIsWellConditioned) {
  // docs/model.md §1: along Eq. 26, cond J <= 1.8 and θ within about -14°..57°.
  const Geometry geometry = default_geometry();
  double worst_condition = 0, min_theta = 10, max_theta = -10;
  for (int k = 0; k <= 2000; ++k) {
    const double t = k * 1e-3;
    const Eigen::Vector3d p(0.2, 0.08 * std::cos(M_PI * t), 0.08 * std::sin(2 * M_PI * t));
    const Eigen::Vector3d theta = inverse_kinematics(geometry, p);
    const Eigen::Matrix3d j = jacobian(geometry, theta);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(j.transpose() * j);
    const Eigen::Vector3d squared = eigen.eigenvalues();  // ascending
    worst_condition = std::max(worst_condition, std::sqrt(squared[2] / squared[0]));
    min_theta = std::min(min_theta, theta.minCoeff());
    max_theta = std::max(max_theta, theta.maxCoeff());
  }
  EXPECT_LE(worst_condition, 1.8);
  EXPECT_GT(min_theta * 180 / M_PI, -16.0);
  EXPECT_LT(max_theta * 180 / M_PI, 59.0);
}

TEST(Kinematics, QuickAtan2IsWithinTwoUlpOfLibm) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  std::uniform_real_distribution<double> exponent(-30, 30);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double a = angle(rng), scale = std::exp2(exponent(rng));
    const double y = scale * std::sin(a), x = scale * std::cos(a);
    const double expected = std::atan2(y, x);
    const double ulp = std::nextafter(std::abs(expected), kInf) - std::abs(expected);
    worst = std::max(worst, std::abs(quick_atan2(y, x) - expected) / ulp);
  }
  EXPECT_LE(worst, 2.0);
  // The octant edges, the table's nodes, signed zeros, infinities and NaN.
  for (const double y : {0.0, -0.0, 1.0, -1.0, 0.125, 0.375, 1e-300, kInf, -kInf}) {
    for (const double x : {0.0, -0.0, 1.0, -1.0, 0.125, 3.0, -1e-300, kInf, -kInf}) {
      const double expected = std::atan2(y, x);
      EXPECT_NEAR(quick_atan2(y, x), expected, 4e-16 * std::abs(expected)) << "atan2(" << y << ", " << x << ")";
      EXPECT_EQ(std::signbit(quick_atan2(y, x)), std::signbit(expected)) << "atan2(" << y << ", " << x << ")";
    }
  }
  EXPECT_TRUE(std::isnan(quick_atan2(std::nan(""), 1.0)));
  EXPECT_TRUE(std::isnan(quick_atan2(1.0, std::nan(""))));
}

TEST(Kinematics, TrigNearIsLibmToTheLastBits) {
  const Eigen::Vector3d reference(0.3, -1.2, 2.9);
  const Eigen::Vector3d cos_reference = reference.array().cos(), sin_reference = reference.array().sin();
  for (const double step : {0.0, 1e-9, -3e-4, 2e-3, 0.006, -0.02, 0.05, 0.051, -0.7}) {
    // (0.006: one component within the short series' 1/256, two beyond it)
    const Eigen::Vector3d theta = reference + Eigen::Vector3d(step, -step, 0.5 * step);
    Eigen::Vector3d c, s;
    trig_near(theta, reference, cos_reference, sin_reference, c, s);
    EXPECT_LT((c - theta.array().cos().matrix()).cwiseAbs().maxCoeff(), 3e-16) << "step " << step;
    EXPECT_LT((s - theta.array().sin().matrix()).cwiseAbs().maxCoeff(), 3e-16) << "step " << step;
    Eigen::Vector3d in_place_c = cos_reference, in_place_s = sin_reference;  // outputs aliasing the references
    trig_near(theta, reference, in_place_c, in_place_s, in_place_c, in_place_s);
    EXPECT_EQ(in_place_c, c);
    EXPECT_EQ(in_place_s, s);
  }
}

}  // namespace
}  // namespace delta
