#include "delta/model/geometry.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include "delta/errors.hpp"
#include "delta/number_text.hpp"

namespace delta {

namespace {
void require_positive(double value, const char* name) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw InputError(std::string("geometry.") + name + " = " + shortest_text(value) +
                     ": must be a finite number > 0");
  }
}
}  // namespace

Geometry make_geometry(const GeometryParameters& parameters) {
  require_positive(parameters.base_radius, "base_radius");
  require_positive(parameters.platform_radius, "platform_radius");
  require_positive(parameters.disk_radius, "disk_radius");
  require_positive(parameters.rod_length, "rod_length");
  require_positive(parameters.rod_spacing, "rod_spacing");
  if (!(parameters.platform_radius < parameters.base_radius)) {
    throw InputError("geometry.platform_radius = " + shortest_text(parameters.platform_radius) +
                     ": must be < geometry.base_radius = " + shortest_text(parameters.base_radius));
  }
  Geometry geometry;
  geometry.base_radius = parameters.base_radius;
  geometry.platform_radius = parameters.platform_radius;
  geometry.disk_radius = parameters.disk_radius;
  geometry.rod_length = parameters.rod_length;
  for (int i = 0; i < 3; ++i) {
    const double phi = parameters.arm_angles_deg[i] * std::numbers::pi / 180.0;
    geometry.radial[i] = Eigen::Vector3d(0.0, std::sin(phi), std::cos(phi));
    geometry.axis[i] = geometry.radial[i].cross(kAxialDirection);
    geometry.cos_arm_angle[i] = std::cos(phi);
  }
  return geometry;
}

}  // namespace delta
