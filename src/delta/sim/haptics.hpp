#pragma once
// What a rendered wall can be (docs/haptics.md "Passive, stable"): the device's own damping at the
// handle, the stiffness the sampled-data passivity condition allows, the linearised sampled contact
// and its stability, and the judge that tells from a run whether its contact kept oscillating.
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "delta/model/geometry.hpp"
#include "delta/sim/plant.hpp"

namespace delta {

/// The joints' viscous friction b_j [N·m·s/rad] as the handle feels it along the unit `direction`
/// n at `position` [m, W] when it is free in the other directions (a wall pushes along n only):
/// b = 1 / (nᵀ B⁻¹ n) [N·s/m] with B = J⁻ᵀ diag(b_j) J⁻¹ the handle's damping matrix (F = -B Ṗ),
/// i.e. 1 / Σ_j (Jᵀn)_j² / b_j; 0 if a joint that moves along n has no friction. Throws
/// KinematicError when the position is out of reach.
double handle_damping(const Geometry& geometry, const ActuatorParameters& actuator, const Eigen::Vector3d& position,
                      const Eigen::Vector3d& direction);

/// The cable's torsional stiffness k_j [N·m/rad] as the handle feels it along `direction` at
/// `position` with the motors held and the handle free in the other directions, the same series
/// sum: 1 / Σ_j (Jᵀn)_j² / k_j [N/m]. A wall rendered from motor-side angles is this spring in
/// series with the wall's. Throws KinematicError when the position is out of reach.
double handle_cable_stiffness(const Geometry& geometry, const Transmission& transmission, const Eigen::Vector3d& position,
                              const Eigen::Vector3d& direction);

/// Colgate and Schenkel (1997): a wall of stiffness K [N/m] and damping B [N·s/m] rendered with
/// period T [s], zero-order hold and a backward-difference velocity, on a device with physical
/// damping b [N·s/m], is passive when b > K T / 2 + |B|. The largest such K: 2 (b - |B|) / T,
/// 0 when |B| >= b.
double colgate_stiffness_limit(double device_damping, double wall_damping, double period_s);
/// That condition itself: b > K T / 2 + |B|.
bool colgate_passive(double device_damping, double wall_stiffness, double wall_damping, double period_s);

/// The handle, and the hand holding it, linearised at a pose (docs/haptics.md "Stable"): in
/// world coordinates about the pose, mass · P̈ = -damping · Ṗ - hand_stiffness · P + f n, where
/// f is the wall's force, computed at each tick and held for one period. With a cable
/// transmission (`cable`), the loop is the two-mass one in joint coordinates instead (below);
/// `mass` and `damping` are then the ideal gear's, for reference.
struct SampledContact {
  Eigen::Matrix3d mass = Eigen::Matrix3d::Identity();     // Λ + m_h I, Λ = J⁻ᵀ M J⁻¹ [kg]
  Eigen::Matrix3d damping = Eigen::Matrix3d::Zero();      // J⁻ᵀ diag(b_j) J⁻¹ + b_h I [N·s/m]
  double hand_stiffness_N_per_m = 0;                      // k_h, the same in every direction
  Eigen::Vector3d normal = -Eigen::Vector3d::UnitX();     // n, unit, out of the wall
  double period_s = 1e-3;                                 // T
  bool difference_velocity = false;  // the wall's damper sees (d_k - d_{k-1}) / T, else the velocity at the tick

  /// The cable (docs/haptics.md "With the cable"), linearised about the pose with no twist, in
  /// deviations of the arms' angles θ and the motors' φ = θ_m / n [rad]:
  ///   (M + m_h JᵀJ) θ̈ = -b_h JᵀJ θ̇ - k_h JᵀJ θ + k (φ − θ) + c (φ̇ − θ̇),
  ///   J_r φ̈ = -b φ̇ - k (φ − θ) - c (φ̇ − θ̇) + Jᵀ n f,
  /// the wall's depth (and the velocity its damper sees) taken from θ or, with a motor-side
  /// encoder, from φ: d = −nᵀ J θ (or −nᵀ J φ) about the pose.
  struct Cable {
    Eigen::Matrix3d arm_mass = Eigen::Matrix3d::Identity();  // M(θ) + m_h JᵀJ, no rotor [kg·m²]
    Eigen::Matrix3d jacobian = Eigen::Matrix3d::Identity();  // J = ∂P/∂θ [m/rad]
    Eigen::Vector3d rotor_inertia = Eigen::Vector3d::Ones();  // J_r [kg·m²]
    Eigen::Vector3d rotor_damping = Eigen::Vector3d::Zero();  // b, the actuator's viscous friction [N·m·s/rad]
    Eigen::Vector3d stiffness = Eigen::Vector3d::Zero();      // k [N·m/rad]
    Eigen::Vector3d damping = Eigen::Vector3d::Zero();        // c [N·m·s/rad]
    double hand_damping_Ns_per_m = 0;                         // b_h
    bool motor_encoder = false;  // the wall reads φ, else θ
  };
  std::optional<Cable> cable;
};

/// The plant (its rigid-body or lumped mass matrix with the rotors, the joints' viscous friction,
/// the hand if it has one, the cable if it has one, read on `encoder_side`) at `position` [m, W],
/// for a wall along `normal` sampled with `period_s`. Gravity, Coulomb friction, the torque limit,
/// the cable's grip and sensor noise are left out. Throws KinematicError when the position is out
/// of reach.
SampledContact sampled_contact(const Plant& plant, const Eigen::Vector3d& position, const Eigen::Vector3d& normal,
                               double period_s, bool difference_velocity,
                               EncoderSide encoder_side = EncoderSide::joint);

/// The largest |eigenvalue| of the sampled loop (exact zero-order hold) with a wall of stiffness
/// K [N/m] and damping B [N·s/m] that stays in contact: < 1, every motion decays.
double contact_spectral_radius(const SampledContact& contact, double stiffness_N_per_m, double damping_Ns_per_m);

/// -ln(spectral radius) / T [1/s]: the rate at which the slowest motion's amplitude decays
/// (negative: it grows).
double contact_decay_rate(const SampledContact& contact, double stiffness_N_per_m, double damping_Ns_per_m);

/// The frequency of that slowest motion [Hz] as the ticks see it: |arg λ| / (2π T) of the
/// largest |eigenvalue| λ, between 0 and the Nyquist frequency 1/(2T) (a faster mode aliases).
double contact_slowest_frequency_hz(const SampledContact& contact, double stiffness_N_per_m, double damping_Ns_per_m);

/// The largest K [N/m] below which the sampled loop with damping B is stable: the first K >= 0
/// at which the spectral radius reaches 1 (to 1e-6 relative), 0 if it is unstable at K = 0,
/// infinity if it is stable up to kLargestStiffnessSearched.
double contact_stiffness_limit(const SampledContact& contact, double damping_Ns_per_m);
inline constexpr double kLargestStiffnessSearched = 1e9;  // [N/m]

/// Whether a run's contact kept oscillating, from the handle's true depth in the wall while the
/// hand holds still and pushes (docs/haptics.md "Stable"). Each such hold is judged on its second
/// half (the first holds the impact's transient): the contact is stable there when the
/// oscillation's amplitude (half the depth's swing between consecutive extremes) decays, i.e.
/// its fitted exponential rate is positive and more than three standard errors, and the handle
/// does not leave the wall; or when it no longer oscillates (its last swing, or every swing of a
/// hold of at least 0.2 s, below 1 nm). Other holds (too short to show four swings) are not judged.
class HoldJudge {
 public:
  /// One tick at time t [s]: the true depth [m] (> 0 inside), and whether the hand holds (its
  /// reference still and at least 1 mm inside the wall).
  void sample(double t, double depth_m, bool holding);
  /// The run ended (or stopped): judges a hold still open.
  void finish();

  struct Verdict {
    bool judged = false;  // some hold could be judged
    bool stable = true;   // every judged hold was
    double decay_per_s = std::numeric_limits<double>::quiet_NaN();  // the worst judged hold's; NaN: it no longer oscillated
    double hold_start_s = std::numeric_limits<double>::quiet_NaN(), hold_end_s = std::numeric_limits<double>::quiet_NaN();
    bool left_wall = false;  // the worst hold's handle left the wall in its second half
  };
  const Verdict& verdict() const { return verdict_; }

 private:
  struct Swing {
    double t_s, amplitude_m;
  };
  void close_hold();

  bool holding_ = false;
  double start_s_ = 0, last_s_ = 0;
  std::vector<Swing> swings_;       // the open hold's, every stride_-th
  std::vector<std::pair<double, double>> outside_s_;  // when the handle was out of the wall during the open hold [s]
  long swing_count_ = 0, stride_ = 1;
  int direction_ = 0;               // sign of the depth's last non-zero change
  double previous_depth_ = 0, previous_s_ = 0, extreme_depth_ = 0, extreme_s_ = 0;
  bool have_previous_ = false, have_extreme_ = false, was_outside_ = false;
  Verdict verdict_;
};

}  // namespace delta
