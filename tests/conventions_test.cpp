// The conventions pinned by numbers computed outside the code (tests/data/conventions/hand_values.py,
// from docs/model.md §1 alone): a mirrored arm, a flipped joint axis or another assembly branch
// passes every test that builds its expectation with the code's own conventions, but not these.
#include <gtest/gtest.h>

#include <numbers>

#include "delta/model/dynamics.hpp"
#include "delta/model/kinematics.hpp"
#include "test_support.hpp"

namespace delta {
namespace {


TEST(Conventions, DesiredJointAnglesAtTheStartOfThePapersTrajectory) {
  // Eq. 26 at t = 0: X_d = (0.2, 0.08, 0) m. Arm 1 (phi = 0) is the top one, arm 2 (phi = 120°)
  // the lower +y one: y > 0 pulls arm 2 forward less than arm 3.
  const Eigen::Vector3d theta = inverse_kinematics(test::default_geometry(), Eigen::Vector3d(0.2, 0.08, 0.0));
  EXPECT_NEAR(theta[0] / kDegree, 22.543603025135, 1e-9);
  EXPECT_NEAR(theta[1] / kDegree, -6.488739652782, 1e-9);
  EXPECT_NEAR(theta[2] / kDegree, 46.455449657547, 1e-9);
}

TEST(Conventions, ForwardKinematicsOffTheSymmetryPlanes) {
  const Eigen::Vector3d p = forward_kinematics(test::default_geometry(), Eigen::Vector3d(0.3, -0.2, 0.1));
  EXPECT_NEAR(p.x(), 0.169756087791, 1e-11);
  EXPECT_NEAR(p.y(), 0.019399385638, 1e-11);
  EXPECT_NEAR(p.z(), -0.027562479883, 1e-11);
}

TEST(Conventions, RigidGravityTorqueAtAnAsymmetricPose) {
  // G = dV/dtheta by central differences of the potential of every body (platform, half-ring
  // centroids at A_i - r_c n_i, long rods at their middles, short rods), default masses.
  DynamicModel model;
  model.geometry = test::default_geometry();
  model.parameters = rigid_parameters(model.geometry, MassProperties{}, {});
  const Eigen::Vector3d g = gravity_torque(model, evaluate_chain(model.geometry, Eigen::Vector3d(0.3, -0.2, 0.1)));
  EXPECT_NEAR(g[0], -0.143472408, 2e-8);
  EXPECT_NEAR(g[1], 0.023442161, 2e-8);
  EXPECT_NEAR(g[2], 0.040220364, 2e-8);
}

}  // namespace
}  // namespace delta
