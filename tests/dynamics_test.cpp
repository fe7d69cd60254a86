// The dynamic models against an independent Lagrangian built body by body from positions only
// (forward kinematics and arm tips, velocities by central differences), plus invariants.
#include "delta/model/dynamics.hpp"

#include <gtest/gtest.h>

#include <map>

#include <cmath>
#include <functional>
#include <numbers>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
// Odeint's steppers trip GCC's -Wmaybe-uninitialized in their own copy constructors.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <boost/numeric/odeint.hpp>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#include "delta/model/kinematics.hpp"
#include "delta/errors.hpp"
#include "delta/sim/plant.hpp"
#include "delta/sim/plant_kernel.hpp"
#include "test_support.hpp"

namespace delta {
namespace {

using test::default_geometry;
using test::workspace_grid;

// Velocity of a point X(θ) along θ̇ by central differences (h = 1e-6: error ~1e-12 relative).
Eigen::Vector3d point_velocity(const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& point,
                               const Eigen::Vector3d& theta, const Eigen::Vector3d& dtheta) {
  const double h = 1e-6;
  return (point(theta + h * dtheta) - point(theta - h * dtheta)) / (2 * h);
}

// A closed half ring (arc + diameter, uniform) of mass m and radius R, by summing many small
// pieces: its centroid's distance from the diameter's middle and its moment of inertia about the
// axis there, normal to its plane. Independent of the closed forms in the code.
struct HalfRingBySummation {
  double centroid = 0, inertia = 0;
  HalfRingBySummation(double m, double r) {
    const int n = 200000;
    const double arc = std::numbers::pi * r, diameter = 2 * r, density = m / (arc + diameter);
    double first_moment = 0;
    for (int k = 0; k < n; ++k) {
      const double angle = (k + 0.5) * std::numbers::pi / n;  // arc piece at distance r
      const double piece = density * arc / n;
      first_moment += piece * r * std::sin(angle);
      inertia += piece * r * r;
      const double s = -r + (k + 0.5) * diameter / n;  // diameter piece, on the line through the middle
      inertia += density * diameter / n * s * s;
    }
    centroid = first_moment / m;
  }
};

// Summed once per (m, R): the sums are long.
const HalfRingBySummation& summed_half_ring(double m, double r) {
  static std::map<std::pair<double, double>, HalfRingBySummation> cache;
  auto it = cache.find({m, r});
  if (it == cache.end()) it = cache.emplace(std::make_pair(m, r), HalfRingBySummation(m, r)).first;
  return it->second;
}

// docs/model.md §2b body by body: half disks rotate (I_d), top short rods ride at B_i, each long rod has
// T = m/6 (|Ḃ|² + Ḃ·Ṗ + |Ṗ|²) and its weight at its midpoint, platform + bottom rods move with P.
struct IndependentRigidModel {
  Geometry geometry;
  MassProperties masses;
  double gravity = 9.81;

  double disk_inertia() const { return summed_half_ring(masses.half_disk, geometry.disk_radius).inertia; }

  Eigen::Vector3d platform(const Eigen::Vector3d& theta) const { return forward_kinematics(geometry, theta); }

  double kinetic(const Eigen::Vector3d& theta, const Eigen::Vector3d& dtheta) const {
    const Eigen::Vector3d p_dot =
        point_velocity([&](const Eigen::Vector3d& q) { return platform(q); }, theta, dtheta);
    double t = 0.5 * (masses.platform + 3 * masses.short_rod) * p_dot.squaredNorm();
    for (int arm = 0; arm < 3; ++arm) {
      const Eigen::Vector3d b_dot = point_velocity(
          [&](const Eigen::Vector3d& q) { return arm_tip(geometry, arm, q[arm]); }, theta, dtheta);
      t += 0.5 * disk_inertia() * dtheta[arm] * dtheta[arm];
      t += 0.5 * masses.short_rod * b_dot.squaredNorm();
      t += 2 * masses.long_rod / 6 * (b_dot.squaredNorm() + b_dot.dot(p_dot) + p_dot.squaredNorm());
    }
    return t;
  }

  double potential(const Eigen::Vector3d& theta) const {
    const Eigen::Vector3d p = platform(theta);
    const double r_c = summed_half_ring(masses.half_disk, geometry.disk_radius).centroid;
    double v = (masses.platform + 3 * masses.short_rod) * p.z();
    for (int arm = 0; arm < 3; ++arm) {
      const Eigen::Vector3d b = arm_tip(geometry, arm, theta[arm]);
      const Eigen::Vector3d c = p + geometry.platform_radius * geometry.radial[arm];
      const Eigen::Vector3d d = arm_direction(geometry, arm, theta[arm]);
      const Eigen::Vector3d n = geometry.axis[arm].cross(d);
      const Eigen::Vector3d disk_centroid = geometry.base_radius * geometry.radial[arm] - r_c * n;
      v += masses.half_disk * disk_centroid.z() + masses.short_rod * b.z() +
           2 * masses.long_rod * 0.5 * (b.z() + c.z());
    }
    return gravity * v;
  }
};

DynamicModel rigid_model(const MassProperties& masses = {}) {
  DynamicModel model;
  model.geometry = default_geometry();
  model.parameters = rigid_parameters(model.geometry, masses, {});
  return model;
}

TEST(Dynamics, HalfRingConstantsAreTheCorrectedFormulas) {
  const double r = 0.12;
  EXPECT_NEAR(half_ring_centroid(r), 2 * r / (std::numbers::pi + 2), 1e-15);
  // Closed half ring = arc (m_arc R²) + diameter (m_dia (2R)²/12); masses by length πR : 2R.
  const double m = 0.15;
  const double m_arc = m * std::numbers::pi / (std::numbers::pi + 2);
  const double m_dia = m * 2 / (std::numbers::pi + 2);
  EXPECT_NEAR(half_ring_inertia(m, r), m_arc * r * r + m_dia * 4 * r * r / 12, 1e-15);
  // Centroid: arc at 2R/π, diameter at 0.
  EXPECT_NEAR(half_ring_centroid(r), m_arc * 2 * r / std::numbers::pi / m, 1e-15);
  // And both against the ring summed piece by piece (midpoint rule: error ~1e-11 relative).
  const HalfRingBySummation summed(m, r);
  EXPECT_NEAR(half_ring_inertia(m, r), summed.inertia, 1e-10 * summed.inertia);
  EXPECT_NEAR(half_ring_centroid(r), summed.centroid, 1e-10 * summed.centroid);
}

TEST(Dynamics, RigidEnergiesMatchTheBodyByBodyModel) {
  const IndependentRigidModel independent{default_geometry(), MassProperties{}};
  const DynamicModel model = rigid_model();
  for (const Eigen::Vector3d& p : workspace_grid()) {
    const Eigen::Vector3d theta = inverse_kinematics(model.geometry, p);
    const Eigen::Vector3d dtheta = test::test_rate(p);
    const ChainState chain = evaluate_chain(model.geometry, theta, dtheta);
    const double t = independent.kinetic(theta, dtheta);
    EXPECT_NEAR(kinetic_energy(model, chain), t, 1e-9 * t) << "P = " << p.transpose();
    EXPECT_NEAR(0.5 * dtheta.dot(mass_matrix(model, chain) * dtheta), t, 1e-9 * t);
    // Potential up to a constant: compare differences from the home pose.
    const ChainState home = evaluate_chain(model.geometry, Eigen::Vector3d::Zero());
    EXPECT_NEAR(potential_energy(model, chain) - potential_energy(model, home),
                independent.potential(theta) - independent.potential(Eigen::Vector3d::Zero()), 1e-12);
  }
}

TEST(Dynamics, GravityTorqueIsTheGradientOfThePotential) {
  const IndependentRigidModel independent{default_geometry(), MassProperties{}};
  for (const char* kind : {"rigid", "lumped"}) {
    DynamicModel model = rigid_model();
    if (std::string(kind) == "lumped") {
      model.parameters = lumped_parameters(model.geometry, MassProperties{}, RodSplit{}, {});
    }
    for (const Eigen::Vector3d& p : workspace_grid()) {
      const Eigen::Vector3d theta = inverse_kinematics(model.geometry, p);
      const double h = 1e-6;
      Eigen::Vector3d numeric;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d step = h * Eigen::Vector3d::Unit(k);
        numeric[k] = (potential_energy(model, evaluate_chain(model.geometry, theta + step)) -
                      potential_energy(model, evaluate_chain(model.geometry, theta - step))) / (2 * h);
      }
      const Eigen::Vector3d analytic = gravity_torque(model, evaluate_chain(model.geometry, theta));
      EXPECT_LT((analytic - numeric).norm(), 1e-8) << kind << " P = " << p.transpose();
      if (std::string(kind) == "rigid") {
        Eigen::Vector3d body_by_body;
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d step = h * Eigen::Vector3d::Unit(k);
          body_by_body[k] = (independent.potential(theta + step) - independent.potential(theta - step)) / (2 * h);
        }
        EXPECT_LT((analytic - body_by_body).norm(), 1e-8) << "P = " << p.transpose();
      }
    }
  }
}

TEST(Dynamics, RigidInverseDynamicsSatisfiesLagrangesEquations) {
  // τ = d/dt(∂T/∂θ̇) - ∂T/∂θ + ∂V/∂θ, every term by finite differences of the independent
  // energies along θ(s) = θ + θ̇ s + ½ θ̈ s². Nested differences: tolerance 1e-6 N·m.
  const IndependentRigidModel independent{default_geometry(), MassProperties{}};
  const DynamicModel model = rigid_model();
  const double h = 1e-4;
  auto momentum = [&](const Eigen::Vector3d& theta, const Eigen::Vector3d& dtheta) {
    Eigen::Vector3d p;  // ∂T/∂θ̇ by central differences (T is quadratic in θ̇: exact up to rounding)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d step = Eigen::Vector3d::Unit(k);
      p[k] = (independent.kinetic(theta, dtheta + step) - independent.kinetic(theta, dtheta - step)) / 2;
    }
    return p;
  };
  int checked = 0;
  for (const Eigen::Vector3d& point : workspace_grid()) {
    if (++checked % 4 != 0) continue;  // a quarter of the grid keeps this test quick
    const Eigen::Vector3d theta = inverse_kinematics(model.geometry, point);
    const Eigen::Vector3d dtheta = test::test_rate(point);
    const Eigen::Vector3d ddtheta(3.0, -2.0, 1.5);
    const Eigen::Vector3d p_plus = momentum(theta + h * dtheta + 0.5 * h * h * ddtheta, dtheta + h * ddtheta);
    const Eigen::Vector3d p_minus = momentum(theta - h * dtheta + 0.5 * h * h * ddtheta, dtheta - h * ddtheta);
    Eigen::Vector3d lagrange = (p_plus - p_minus) / (2 * h);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d step = h * Eigen::Vector3d::Unit(k);
      lagrange[k] -= (independent.kinetic(theta + step, dtheta) - independent.kinetic(theta - step, dtheta)) / (2 * h);
      lagrange[k] += (independent.potential(theta + step) - independent.potential(theta - step)) / (2 * h);
    }
    const Eigen::Vector3d tau =
        inverse_dynamics(model, evaluate_chain(model.geometry, theta, dtheta), ddtheta);
    EXPECT_LT((tau - lagrange).norm(), 1e-6) << "P = " << point.transpose() << "\n tau = "
                                             << tau.transpose() << "\n Lagrange = " << lagrange.transpose();
  }
}

TEST(Dynamics, MassMatrixIsSymmetricPositiveDefiniteOverTheWorkspace) {
  const Geometry geometry = default_geometry();
  const std::vector<BaseParameters> models{
      rigid_parameters(geometry, {}, {}), lumped_parameters(geometry, {}, RodSplit{}, {}),
      lumped_parameters(geometry, {}, RodSplit{0.5, 0.5}, {})};
  for (const BaseParameters& parameters : models) {
    const DynamicModel model{geometry, parameters, 9.81};
    for (const Eigen::Vector3d& p : workspace_grid()) {
      const Eigen::Matrix3d m = mass_matrix(model, evaluate_chain(geometry, inverse_kinematics(geometry, p)));
      EXPECT_LT((m - m.transpose()).norm(), 1e-15 * m.norm());
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(m);
      EXPECT_GT(eigen.eigenvalues().minCoeff(), 0.0) << "P = " << p.transpose();
    }
  }
}

TEST(Dynamics, RigidEqualsLumpedWhenTheLongRodsAreMassless) {
  MassProperties masses;
  masses.long_rod = 0.0;
  const Geometry geometry = default_geometry();
  const DynamicModel rigid{geometry, rigid_parameters(geometry, masses, {}), 9.81};
  for (double alpha : {0.0, 0.5, 2.0 / 3.0, 1.0}) {
    const DynamicModel lumped{geometry, lumped_parameters(geometry, masses, RodSplit{alpha, alpha}, {}), 9.81};
    for (const Eigen::Vector3d& p : workspace_grid()) {
      const ChainState chain = evaluate_chain(geometry, inverse_kinematics(geometry, p), test::test_rate(p));
      const Eigen::Vector3d ddtheta(1.0, -0.5, 2.0);
      EXPECT_LT((inverse_dynamics(rigid, chain, ddtheta) - inverse_dynamics(lumped, chain, ddtheta)).norm(), 1e-14);
    }
  }
  // With massive rods the models differ, by the cross term and the gravity split.
  const DynamicModel heavy_rigid{geometry, rigid_parameters(geometry, {}, {}), 9.81};
  const DynamicModel heavy_lumped{geometry, lumped_parameters(geometry, {}, RodSplit{}, {}), 9.81};
  const ChainState chain = evaluate_chain(geometry, Eigen::Vector3d(0.2, 0.1, -0.1), Eigen::Vector3d(1, 2, 3));
  EXPECT_GT((inverse_dynamics(heavy_rigid, chain, Eigen::Vector3d::Ones()) -
             inverse_dynamics(heavy_lumped, chain, Eigen::Vector3d::Ones())).norm(), 1e-3);
}

TEST(Dynamics, LumpedParametersFollowThePapersCorrectedEquations) {
  const Geometry geometry = default_geometry();
  const MassProperties m;
  const BaseParameters p = lumped_parameters(geometry, m, RodSplit{}, {});
  const double r = geometry.disk_radius;
  EXPECT_NEAR(p.end_effector_mass, m.platform + 3 * (2.0 / 3.0 * m.long_rod + m.short_rod), 1e-15);  // Eq. 2
  const double m_p = 2.0 / 3.0 * 2 * m.long_rod + m.short_rod;  // Eq. 13
  EXPECT_NEAR(p.arm_inertia, half_ring_inertia(m.half_disk, r) + m_p * r * r, 1e-15);  // Eqs. 14-15 corrected
  EXPECT_NEAR(p.arm_gravity_moment, m_p * r, 1e-15);
  EXPECT_NEAR(p.disk_gravity_moment, m.half_disk * 2 * r / (std::numbers::pi + 2), 1e-15);
  // Overrides replace the half-ring formulas.
  const BaseParameters literal = lumped_parameters(geometry, m, RodSplit{}, DiskOverrides{0.05, 0.002});
  EXPECT_EQ(literal.disk_gravity_moment, m.half_disk * 0.05);
  EXPECT_EQ(literal.arm_inertia, 0.002 + m_p * r * r);
}

TEST(Dynamics, InverseDynamicsIsTheMassMatrixTimesTheAccelerationPlusTheBias) {
  // inverse_dynamics never forms M; it must still equal M θ̈ + C θ̇ + G.
  const Geometry geometry = default_geometry();
  for (const DynamicModel& model : {rigid_model(), DynamicModel{geometry, lumped_parameters(geometry, {}, RodSplit{}, {}), 9.81}}) {
    for (const Eigen::Vector3d& p : workspace_grid()) {
      const ChainState chain = evaluate_chain(geometry, inverse_kinematics(geometry, p), test::test_rate(p));
      const Eigen::Vector3d ddtheta(3.0 - 20 * p.z(), 1.5 + 10 * p.y(), -2.0 + 4 * p.x());
      const Eigen::Vector3d expected = mass_matrix(model, chain) * ddtheta + bias_torque(model, chain);
      EXPECT_LT((inverse_dynamics(model, chain, ddtheta) - expected).norm(), 1e-14 * (1 + expected.norm()))
          << "P = " << p.transpose();
    }
  }
}

// The reference right-hand side: what the integrator's fast path replaces.
Eigen::Vector3d reference_acceleration(const Plant& plant, const Eigen::Vector3d& theta, const Eigen::Vector3d& dtheta,
                                       const Eigen::Vector3d& torque) {
  return forward_dynamics(plant, evaluate_chain(plant.model.geometry, theta, dtheta), torque, 0.0);
}

TEST(PlantKernel, GivesTheReferenceAccelerationOverTheWorkspace) {
  const Geometry geometry = default_geometry();
  Plant rigid;
  rigid.model = rigid_model();
  Plant lumped;
  lumped.model = DynamicModel{geometry, lumped_parameters(geometry, {}, RodSplit{}, {}), 9.81};
  Plant lossy = rigid;  // friction of both kinds and reflected rotor inertia, different per joint
  lossy.actuator.rotor_inertia = Eigen::Vector3d(1e-4, 2e-4, 3e-4);
  lossy.actuator.viscous_friction = Eigen::Vector3d(0.01, 0.02, 0.0);
  lossy.actuator.coulomb_friction = Eigen::Vector3d(0.05, 0.0, 0.02);
  for (const Plant* plant : {&rigid, &lumped, &lossy}) {
    const PlantKernel kernel(*plant);
    ASSERT_TRUE(kernel.applies());
    for (const Eigen::Vector3d& p : workspace_grid()) {
      const Eigen::Vector3d theta = inverse_kinematics(geometry, p);
      const Eigen::Vector3d dtheta = 3.0 * test::test_rate(p);
      const Eigen::Vector3d torque(0.3 - p.y(), -0.2 + 2 * p.z(), 0.1);
      const Eigen::Vector3d expected = reference_acceleration(*plant, theta, dtheta, torque);
      Eigen::Vector3d ddtheta;
      ASSERT_TRUE(kernel.acceleration(dtheta, theta.array().cos(), theta.array().sin(), torque, ddtheta));
      EXPECT_LT((ddtheta - expected).norm(), 1e-12 * expected.norm()) << "P = " << p.transpose();
    }
  }
  Plant held = rigid;
  held.hand = Hand{};
  EXPECT_FALSE(PlantKernel(held).applies());  // a hand takes the reference path
}

TEST(PlantIntegrator, Rk4IsOdeintsRungeKutta4OnTheReferenceRightHandSide) {
  // The integrator writes RK4 out by hand over its fast right-hand side; Odeint's runge_kutta4
  // over the reference one (evaluate_chain, forward_dynamics) must land on the same state, from
  // states across the workspace, with 1 and 3 substeps over 1 ms.
  Plant plant;
  plant.model = rigid_model();
  plant.actuator.viscous_friction = Eigen::Vector3d(0.01, 0.02, 0.0);
  plant.actuator.coulomb_friction = Eigen::Vector3d(0.05, 0.0, 0.02);
  const auto reference_system = [&](const Eigen::Vector3d& torque) {
    return [&plant, torque](const PlantState& x, PlantState& dxdt, double) {
      const Eigen::Vector3d theta(x[0], x[1], x[2]), dtheta(x[3], x[4], x[5]);
      const Eigen::Vector3d ddtheta = reference_acceleration(plant, theta, dtheta, torque);
      for (int i = 0; i < 3; ++i) {
        dxdt[i] = x[i + 3];
        dxdt[i + 3] = ddtheta[i];
      }
    };
  };
  const double period = 1e-3;
  for (int substeps : {1, 3}) {
    plant.integrator.method = IntegratorMethod::rk4;
    plant.integrator.substeps = substeps;
    for (const Eigen::Vector3d& p : workspace_grid()) {
      const Eigen::Vector3d theta = inverse_kinematics(plant.model.geometry, p);
      const Eigen::Vector3d dtheta = 3.0 * test::test_rate(p);
      const Eigen::Vector3d torque(0.3 - p.y(), -0.2 + 2 * p.z(), 0.1);
      PlantState start;
      for (int i = 0; i < 3; ++i) {
        start[i] = theta[i];
        start[i + 3] = dtheta[i];
      }
      PlantState expected = start;
      boost::numeric::odeint::runge_kutta4<PlantState> stepper;
      const double h = period / substeps;
      for (int k = 0; k < substeps; ++k) stepper.do_step(reference_system(torque), expected, k * h, h);
      PlantState state = start;
      PlantIntegrator integrator(plant);
      integrator.advance(state, torque, 0.0, period);
      EXPECT_EQ(integrator.right_hand_side_evaluations(), 4 * substeps);
      for (int i = 0; i < 6; ++i) {
        EXPECT_NEAR(state[i], expected[i], 1e-13 * (1 + std::abs(expected[i]))) << "P = " << p.transpose() << ", x" << i;
      }
    }
  }
}

TEST(PlantKernel, DeclinesExactlyWhereTheReferenceThrows) {
  // Over a coarse grid of joint angles, far beyond the workspace: where the reference throws
  // (rods that cannot close, a singular pose) the kernel declines, and the integrator then asks the
  // reference for the error; everywhere else the two agree.
  Plant plant;
  plant.model = rigid_model();
  const PlantKernel kernel(plant);
  const Eigen::Vector3d rate(0.1, -0.2, 0.3), torque(0.05, 0.0, -0.05);
  std::map<KinematicError::Kind, int> declined;
  int agreed = 0;
  for (double a = -2.4; a <= 2.41; a += 0.4) {
    for (double b = -2.4; b <= 2.41; b += 0.4) {
      for (double c = -2.4; c <= 2.41; c += 0.4) {
        const Eigen::Vector3d theta(a, b, c);
        Eigen::Vector3d ddtheta;
        const bool done = kernel.acceleration(rate, theta.array().cos(), theta.array().sin(), torque, ddtheta);
        try {
          const Eigen::Vector3d expected = reference_acceleration(plant, theta, rate, torque);
          ASSERT_TRUE(done) << "theta = " << theta.transpose();
          EXPECT_LT((ddtheta - expected).norm(), 1e-10 * expected.norm()) << "theta = " << theta.transpose();
          ++agreed;
        } catch (const KinematicError& error) {
          EXPECT_FALSE(done) << "theta = " << theta.transpose() << ": " << error.what();
          ++declined[error.kind()];
        }
      }
    }
  }
  EXPECT_GT(agreed, 100);
  EXPECT_GT(declined[KinematicError::Kind::out_of_workspace], 10);
  EXPECT_GT(declined[KinematicError::Kind::parallel_singularity] + declined[KinematicError::Kind::serial_singularity], 0);
}

}  // namespace
}  // namespace delta
