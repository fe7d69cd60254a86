// Values far outside a haptic device's range (plausibility.hpp).
#include "delta/commands/plausibility.hpp"

#include <cmath>

#include "delta/io/json_reader.hpp"

namespace delta {

namespace {

// The node at a dotted path of the resolved config, or null.
const nlohmann::json* node_at(const nlohmann::json& resolved, const std::string& path) {
  const nlohmann::json* node = &resolved;
  for (std::size_t start = 0;;) {
    const std::size_t dot = path.find('.', start);
    const std::string key = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!node->is_object() || !node->contains(key)) return nullptr;
    node = &(*node)[key];
    if (dot == std::string::npos) return node;
    start = dot + 1;
  }
}

struct Rule {
  const char* path;
  const char* unit;    // the unit the key is in
  double low, high;    // a haptic device's range (inclusive); outside it, warn
  const char* range;   // the range in words
  double slip_factor;  // what the value becomes if the likely slip is corrected
  const char* slip;    // the likely slip
};

// Ranges: a desktop haptic device (the paper's is 0.24 m rods, 10-150 g parts, a 1 kHz loop).
// A value is only flagged when it is far outside, where the slip named explains it.
constexpr Rule kRules[] = {
    {"controller.period", "s", 1e-5, 0.05, "1e-5 to 0.05 s, a 20 Hz to 100 kHz loop", 1e-3, "milliseconds written as seconds"},
    {"plant.masses.platform", "kg", 0, 5, "up to 5 kg", 1e-3, "grams written as kilograms"},
    {"plant.masses.long_rod", "kg", 0, 5, "up to 5 kg", 1e-3, "grams written as kilograms"},
    {"plant.masses.short_rod", "kg", 0, 5, "up to 5 kg", 1e-3, "grams written as kilograms"},
    {"plant.masses.half_disk", "kg", 0, 5, "up to 5 kg", 1e-3, "grams written as kilograms"},
    {"controller.model.masses.platform", "kg", 0, 5, "up to 5 kg", 1e-3, "grams written as kilograms"},
    {"controller.model.masses.long_rod", "kg", 0, 5, "up to 5 kg", 1e-3, "grams written as kilograms"},
    {"controller.model.masses.short_rod", "kg", 0, 5, "up to 5 kg", 1e-3, "grams written as kilograms"},
    {"controller.model.masses.half_disk", "kg", 0, 5, "up to 5 kg", 1e-3, "grams written as kilograms"},
    {"geometry.base_radius", "m", 0, 2, "up to 2 m", 1e-3, "millimetres written as metres"},
    {"geometry.platform_radius", "m", 0, 2, "up to 2 m", 1e-3, "millimetres written as metres"},
    {"geometry.disk_radius", "m", 0, 2, "up to 2 m", 1e-3, "millimetres written as metres"},
    {"geometry.rod_length", "m", 0, 2, "up to 2 m", 1e-3, "millimetres written as metres"},
    {"geometry.rod_spacing", "m", 0, 2, "up to 2 m", 1e-3, "millimetres written as metres"},
    {"gravity", "m/s^2", 0, 30, "0 to 30 m/s^2; 9.81 on Earth", 1e-2, "cm/s^2 written as m/s^2"},
    {"sensors.theta_noise_std", "rad", 0, 0.1, "up to 0.1 rad", M_PI / 180, "degrees written as radians"},
    {"plant.actuator.rotor_inertia", "kg m^2", 0, 0.1, "up to 0.1 kg m^2", 1e-4, "kg cm^2 written as kg m^2"},
    {"plant.transmission.cable.free_length", "m", 0, 2, "up to 2 m", 1e-3, "millimetres written as metres"},
    {"plant.hand.mass", "kg", 0, 5, "up to 5 kg, a hand and forearm", 1e-3, "grams written as kilograms"},
};

}  // namespace

std::vector<std::string> plausibility_warnings(const nlohmann::json& resolved) {
  std::vector<std::string> warnings;
  for (const Rule& rule : kRules) {
    std::vector<double> values;  // a number, or each joint's of a per-joint array
    if (const nlohmann::json* node = node_at(resolved, rule.path)) {
      if (node->is_number()) values.push_back(node->get<double>());
      if (node->is_array()) {
        for (const nlohmann::json& element : *node) {
          if (element.is_number()) values.push_back(element.get<double>());
        }
      }
    }
    for (const double x : values) {
      // Negative values and zero where it is wrong are the schema's and the loader's errors.
      if (x <= rule.high && (x >= rule.low || x <= 0)) continue;
      std::string line = std::string(rule.path) + " = " + format_number(x) + " " + rule.unit + " is far outside a haptic device's range (" +
                         rule.range + ")";
      const double corrected = x * rule.slip_factor;
      if (x > rule.high && corrected >= rule.low && corrected <= rule.high) {
        line += std::string("; ") + rule.slip + "? then write " + format_number(corrected, 6);
      }
      warnings.push_back(line);
      break;  // one line per key
    }
  }
  return warnings;
}

}  // namespace delta
