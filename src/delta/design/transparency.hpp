#pragma once
// `delta-sim transparency`: what the hand feels of an impedance-controlled device (docs/haptics.md
// "Transparency"). At the config's pose, along each direction asked for, the hand's reference
// (plant.hand) moves in a sine and the force between hand and handle is measured:
// - free space (the environment taken away): a slow and a fast motion, and the least-squares fit
//   F = m a + b v + f sign(v) + k (x − x₀) + c of the felt force along the direction (x, v, a of
//   the true handle, whatever the controller's sensors read);
// - the rendered environment (its spring; walls are taken away): stepped sines from low_hz to
//   high_hz, and the felt impedance Z(jω) = F̂ / (jω X̂) from the fundamental's Fourier
//   coefficients over whole periods, beside the spring's own Z_r(jω) = B + K / (jω).
// The felt force is the one the handle gets from the hand, F_h − m_h P̈: the hand's own mass is
// not the device's. Each measurement is made as configured and, to compare, without friction and
// inertia compensation (gravity compensation as configured). SI units, world frame W.
#include <complex>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "delta/commands/config.hpp"

namespace delta {

struct TransparencyRequest {
  std::vector<Eigen::Vector3d> directions;  // unit vectors, W; empty: x, y and z
  double amplitude_m = 0.002;               // of the hand's reference, the frequency test
  double low_hz = 0.1, high_hz = 30.0;      // the frequency test's band
  int frequencies = 13;                     // stepped sines, logarithmically spaced, both ends included
  double free_space_amplitude_m = 0.01;     // of the hand's reference, the free-space motions
  double slow_hz = 0.5, fast_hz = 2.0;      // the free-space motions
  bool compare = true;                      // also measure without friction and inertia compensation
  int jobs = 0;                             // threads; 0: one per CPU
};

/// The fit of the felt force in free space along one direction (NaN: the runs failed).
struct FeltDynamics {
  double mass_kg = 0, friction_N = 0, damping_Ns_per_m = 0, stiffness_N_per_m = 0, offset_N = 0;
  /// The check of friction_N by energy: what the hand loses per metre of path over whole periods,
  /// less the fitted damping's share [N]. The fit is over sliding samples only; this is over all.
  double friction_from_energy_N = 0;
  double residual_rms_N = 0;
  long samples = 0;
};

/// One stepped sine.
struct ImpedancePoint {
  double frequency_hz = 0;
  std::complex<double> felt, rendered;  // Z [N·s/m]; rendered 0 in free space
  double handle_amplitude_m = 0, force_amplitude_N = 0;
  double error_db() const;   // 20 log₁₀ |felt / rendered| (NaN when nothing is rendered)
  double error_deg() const;  // arg(felt / rendered) in (−180, 180]
};

/// One direction, as configured or without compensation.
struct AxisTransparency {
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
  FeltDynamics free_space;
  std::vector<ImpedancePoint> points;
  double max_error_db_to_10hz = 0, max_error_deg_to_10hz = 0;  // the largest |error| at f <= 10 Hz (NaN: none)
  bool saturated = false;  // a motor reached its torque limit in one of the runs
  std::string free_space_note;  // why free_space holds no numbers (a motor at its limit), or ""
  std::vector<std::string> failures;  // runs that failed: which and why
};

/// The apparent mass 1/(nᵀ J M⁻¹ Jᵀ n) over a free-space stroke, pose ± amplitude along n [kg].
struct StrokeMass {
  double least_kg = 0, largest_kg = 0, mean_kg = 0;
  /// ± (largest − least) / (2 mean): past kStrokeMassVariation a felt mass is no single number.
  double variation() const { return (largest_kg - least_kg) / (2 * mean_kg); }
};

/// A variation of the apparent mass over the stroke (±) past which transparency warns that the felt
/// mass (a fit of one constant mass) has no single right answer: ±5 %.
inline constexpr double kStrokeMassVariation = 0.05;

struct TransparencyOutcome {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();   // the handle's position at rest [m]
  std::vector<double> apparent_mass_kg;             // per direction: 1 / (nᵀ J M⁻¹ Jᵀ n), the linearised device
  std::vector<StrokeMass> apparent_mass_stroke;     // per direction: the same over the free-space stroke
  std::vector<AxisTransparency> compensated;        // as configured
  std::vector<AxisTransparency> uncompensated;      // without friction and inertia compensation (if compare)
  nlohmann::json summary;
  std::filesystem::path csv_file, summary_file;
  long runs = 0, failed_runs = 0;
  double wall_time_s = 0;
  bool ok() const { return failed_runs == 0; }
};

/// The rendered environment's impedance along `direction` at `frequency_hz`: its spring's
/// nᵀ B n + nᵀ K n / (jω) [N·s/m] (0 for free space and walls).
std::complex<double> rendered_impedance(const Environment& environment, const Eigen::Vector3d& direction, double frequency_hz);

/// The stepped sines' frequencies: `count` points from low to high, logarithmically spaced.
std::vector<double> transparency_frequencies(const TransparencyRequest& request);

/// How a request's options are named where it was given: the command line's flags, or a sweep
/// file's `transparency` keys.
struct RequestNames {
  std::string amplitude = "--amplitude", free_amplitude = "--free-amplitude", band = "--band";
};

/// What keeps the request from being measured on this config, each a line naming the option: the
/// config is not an impedance controller with a hand; a stepped sine above the control loop's
/// Nyquist frequency; a probe whose reference leaves the reachable workspace (naming the axis and
/// how far the handle can go from its rest pose along it). Checked before any run starts.
std::vector<std::string> transparency_problems(const LoadedConfig& config, const TransparencyRequest& request,
                                               const RequestNames& names = {});

/// The request's own ranges and transparency_problems: InputError (InputProblems for several).
void check_transparency(const LoadedConfig& config, const TransparencyRequest& request);

/// Measures without writing (the library's entry; `write_transparency` writes what it returns).
/// InputError when the config is not an impedance controller with a hand, or a request is out of
/// range or of reach (transparency_problems). Failed runs are recorded in the outcome (their numbers NaN), not thrown.
TransparencyOutcome measure_transparency(const LoadedConfig& config, const TransparencyRequest& request,
                                         const std::function<void(double)>& progress = {});

/// Measures and writes `out`/transparency.csv (one row per direction, compensation and frequency)
/// and `out`/transparency-summary.json, swapped in together. `extra` keys go into the summary
/// (a sweep's config_hash).
TransparencyOutcome write_transparency(const LoadedConfig& config, const TransparencyRequest& request,
                                       const std::filesystem::path& out, const std::function<void(double)>& progress = {},
                                       const nlohmann::json& extra = nlohmann::json::object());

/// A sweep file's `transparency` object (schemas/sweep.schema.json, defaults filled in) as a request.
TransparencyRequest transparency_request(const nlohmann::json& request);

/// transparency.csv's columns, in order.
const std::vector<std::string>& transparency_columns();

}  // namespace delta
