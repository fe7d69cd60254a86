#pragma once
// The choice of plant stepper (sim/plant.hpp's PlantStepper): the native plant or MuJoCo's.
#include <memory>

#include "delta/sim/plant.hpp"

namespace delta {

/// The stepper for `plant` starting from `initial`. Throws InputError for a MuJoCo plant in a
/// build without MuJoCo.
std::unique_ptr<PlantStepper> make_plant_stepper(const Plant& plant, const PlantState& initial);

}  // namespace delta
