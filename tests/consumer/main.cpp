// Uses the installed delta-sim library: loads a config, checks forward against inverse kinematics
// at a pose, and runs 3 s of the closed loop; prints the tracking error after the settle time.
//   consumer CONFIG      (exit 0 when the kinematics agree and the run is ok)
#include <cstdio>
#include <exception>

#include "delta/commands/config.hpp"
#include "delta/model/kinematics.hpp"
#include "delta/loop/simulation.hpp"
#include "delta/version.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer CONFIG\n");
    return 2;
  }
  try {
    const delta::LoadedConfig config = delta::load_config(argv[1], {"duration=3"});
    const delta::Geometry& geometry = config.scenario.plant.model.geometry;
    const Eigen::Vector3d theta(0.1, 0.2, 0.3);
    const double round_trip =
        (delta::inverse_kinematics(geometry, delta::forward_kinematics(geometry, theta)) - theta).norm();
    const delta::RunOutcome outcome = delta::simulate(config.scenario, nullptr);
    std::printf("delta-sim %s: IK(FK(theta)) - theta = %.1e rad; %ld ticks, %s, settled max error %.3f mm\n",
                delta::kVersion, round_trip, outcome.steps, outcome.status(), outcome.metrics.settled_max * 1e3);
    return round_trip < 1e-9 && outcome.ok ? 0 : 1;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "consumer: %s\n", error.what());
    return 2;
  }
}
