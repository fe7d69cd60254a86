#pragma once
// Values far outside a desktop haptic device's range, which are almost always a unit slip
// (`controller.period = 1` meant 1 ms; `plant.masses.long_rod = 40` meant 40 g). They are
// warnings, not errors: a study may mean them. Each names the key, the value, the device's range
// and the likely slip.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace delta {

/// One line per implausible value of a config document (as given, or resolved) ("controller.period = 1 s: ..."), in key
/// order; empty when every value is in a haptic device's range.
std::vector<std::string> plausibility_warnings(const nlohmann::json& resolved);

}  // namespace delta
