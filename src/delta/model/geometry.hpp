#pragma once
// Geometry of the horizontally mounted modified delta (docs/model.md §1).
// World frame W: origin at the centre of the fixed base, x along the delta's axis toward the
// user, z up, y = z × x. The base plane is the y-z plane.
#include <array>
#include <numbers>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace delta {

/// One degree [rad]: configs give angles in degrees where a key ends in `_deg`.
inline constexpr double kDegree = std::numbers::pi / 180.0;

/// Dimensions as a user gives them; defaults are docs/model.md §1's (`data/paper.json`).
struct GeometryParameters {
  double base_radius = 0.10;      // r_b [m], joint A_i = r_b u_i
  double platform_radius = 0.04;  // r_p [m], attachment C_i = P + r_p u_i
  double disk_radius = 0.12;      // R [m], arm tip B_i = A_i + R d_i
  double rod_length = 0.24351;    // L [m], |C_i - B_i| = L
  double rod_spacing = 0.03;      // w [m], parallelogram width; no kinematic effect
  std::array<double, 3> arm_angles_deg{0.0, 120.0, 240.0};  // φ_i, in the base plane from +z toward +y
};

/// The constant geometry: dimensions plus the unit vectors they imply (all in W).
/// Build with make_geometry(), which checks the dimensions.
struct Geometry {
  double base_radius = 0;      // r_b [m]
  double platform_radius = 0;  // r_p [m]
  double disk_radius = 0;      // R [m]
  double rod_length = 0;       // L [m]
  std::array<Eigen::Vector3d, 3> radial;  // u_i = (0, sin φ_i, cos φ_i)
  std::array<Eigen::Vector3d, 3> axis;    // a_i = u_i × e_x, joint axis (right-hand rule for +θ_i)
  std::array<double, 3> cos_arm_angle{};  // cos φ_i = u_i · e_z, used by the gravity terms
};

/// Derives the unit vectors. Throws InputError when a dimension is not positive or the
/// platform is not smaller than the base (r_p < r_b); the message names the parameter.
Geometry make_geometry(const GeometryParameters& parameters);

inline const Eigen::Vector3d kAxialDirection{1.0, 0.0, 0.0};  // e_x
inline const Eigen::Vector3d kUp{0.0, 0.0, 1.0};              // e_z, gravity is -g e_z

}  // namespace delta
