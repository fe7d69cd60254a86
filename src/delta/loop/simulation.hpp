#pragma once
// The closed loop (docs/model.md §3): at each control tick t_k = k·period the sensors read the plant,
// the controller computes a torque, the torque is saturated and held while the plant is
// integrated to t_{k+1}.
#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "delta/sim/controller.hpp"
#include "delta/sim/haptics.hpp"
#include "delta/sim/plant.hpp"
#include "delta/sim/trajectory.hpp"

namespace delta {

enum class VelocitySource {
  plant,       // the plant's joint velocity (like the ADAMS block's dtheta output)
  difference,  // backward difference of the sensed angle over one period
};

/// A force sensor between the hand and the handle (sensors.handle_force, docs/haptics.md): it
/// reads F_h − m_h P̈ at each tick (the acceleration the last tick's torque gave), plus Gaussian
/// noise per world axis, through a first-order low-pass of `bandwidth_hz` (0: none).
struct HandleForceSensor {
  double noise_std_N = 0;
  double bandwidth_hz = 0;
};

/// Sensing (docs/model.md §2b); default ideal.
struct SensorSettings {
  double theta_noise_std = 0;       // [rad], Gaussian, added to the sensed angle
  double tau_noise_std = 0;         // [N·m], Gaussian, on the logged torque only
  double tau_noise_correlation_time_s = 0;  // [s], 0: white; else AR(1), exp(-Δt/τ_c) between logged rows
  long encoder_counts_per_rev = 0;  // 0: no quantization; else θ is rounded to 2π/counts
  std::uint64_t seed = 1;           // same seed, same log, bit for bit
  VelocitySource velocity = VelocitySource::plant;
  EncoderSide encoder_side = EncoderSide::joint;
  std::optional<HandleForceSensor> handle_force;  // set: the handle has a force sensor
  /// The angle and rate sensors are exact (the handle's force sensor aside).
  bool ideal() const {
    return theta_noise_std == 0 && encoder_counts_per_rev == 0 && velocity == VelocitySource::plant &&
           encoder_side == EncoderSide::joint;
  }
};

struct InitialState {
  Eigen::Vector3d theta = Eigen::Vector3d::Zero();   // [rad]
  Eigen::Vector3d dtheta = Eigen::Vector3d::Zero();  // [rad/s]
};

/// Everything one run needs.
struct Scenario {
  Plant plant;
  ControllerSettings controller;
  std::shared_ptr<const Trajectory> trajectory;
  InitialState initial;
  double duration_s = 5.0;
  SensorSettings sensors;
  double settle_time_s = 2.0;  // metrics.settle_time: "settled" metrics use t >= this
  long decimation = 1;         // log every n-th tick
};

/// What a virtual wall or a hand adds to a log row (docs/haptics.md "The log").
struct ContactRow {
  double penetration = 0;  // wall_penetration [m]: the wall's depth d at the sensed handle
  double wall_force = 0;   // [N], along the wall's normal
  double wall_work = 0;    // ∫ τ_wall·θ̇ dt = ∫ F_wall·Ṗ dt so far [J]: > 0, the wall gave energy
  Eigen::Vector3d hand_force = Eigen::Vector3d::Zero();  // F_h on the handle [N], W
  double passivity_energy = 0;  // the passivity observer's E [J] (controller.passivity)
  Eigen::Vector3d true_position = Eigen::Vector3d::Zero();  // the handle's true P [m], W (not a log column)
};

/// One row of the log (docs/model.md §4 columns).
struct LogRow {
  double t = 0;              // [s]
  Eigen::Vector3d theta;     // sensed [rad]
  Eigen::Vector3d dtheta;    // sensed [rad/s]
  Eigen::Vector3d ddtheta;   // the plant's true acceleration just after τ is applied [rad/s²]
  Eigen::Vector3d tau;       // applied joint torque (+ measurement noise if any) [N·m]
  Eigen::Vector3d theta_d;   // desired [rad]
  Eigen::Vector3d position;  // FK of the sensed θ [m], W
  Eigen::Vector3d position_d;  // desired [m], W
  ContactRow contact;          // logged when the scenario has a wall or a hand
};

/// The log's column names, in order (docs/model.md §4).
const std::vector<std::string>& log_columns();
/// True when the scenario renders a wall or has a hand: its log has the contact columns too.
bool logs_contact(const Scenario& scenario);
/// The columns of the scenario's log: log_columns(), then with a wall or a hand wall_penetration,
/// wall_force, wall_work, hand_force_x, hand_force_y, hand_force_z; with controller.passivity,
/// passivity_energy last.
std::vector<std::string> log_columns(const Scenario& scenario);
/// Most values a row has (with the contact columns).
inline constexpr int kMaxLogValues = 29;
/// Flattens a row into log_columns() order (22 values, 28 with `contact`, one more with
/// `passivity`: passivity_energy last); returns the count.
int flatten(const LogRow& row, double* values, bool contact = false, bool passivity = false);

class LogSink {
 public:
  virtual ~LogSink() = default;
  virtual void write(const LogRow& row) = 0;
};

/// Tracking error |X - X_d| of the true platform position [m], and torque peaks [N·m].
struct TrackingMetrics {
  double rms = 0, max = 0, settled_rms = 0, settled_max = 0;
  Eigen::Vector3d max_abs_torque = Eigen::Vector3d::Zero();
  Eigen::Vector3d settled_max_abs_torque = Eigen::Vector3d::Zero();
  long samples = 0, settled_samples = 0;
  /// False when no sample reached the settle time (the run was shorter, or stopped before):
  /// the settled figures are then undefined, not 0.
  bool settled() const { return settled_samples > 0; }
};

/// A wall's or a hand's contact over a run (docs/haptics.md "Passive, stable").
struct ContactMetrics {
  bool present = false;  // the scenario has a wall or a hand
  double peak_penetration_m = 0, peak_wall_force_N = 0, peak_hand_force_N = 0;
  double wall_work_J = 0;       // ∫ F_wall·Ṗ dt over the run
  double friction_loss_J = 0;   // ∫ friction·θ̇ dt over the periods in contact
  double stored_J = 0;          // ½ K d² left in the wall's spring at the end
  double stored_at_start_J = 0; // ½ K d₀² in it at the first tick (a handle that starts inside the wall)
  /// wall_work + stored - stored_at_start - friction_loss: > 0, the device (wall and mechanism)
  /// gave the hand more energy than it took over the contact: not passive.
  double energy_generated_J = 0;
  double contact_time_s = 0;
  long contacts = 0;  // times the handle entered the wall
  long bounces = 0;   // times it came back after leaving while the hand's reference was >= 1 mm inside
  double last_bounce_s = std::numeric_limits<double>::quiet_NaN();  // [s], NaN: none
  /// The hand pushes (its reference >= 1 mm inside the wall) from push_start_s to push_end_s [s]
  /// (NaN: never).
  double push_start_s = std::numeric_limits<double>::quiet_NaN(), push_end_s = std::numeric_limits<double>::quiet_NaN();
  /// The device gave the hand more energy than it took over this run's contact.
  bool generated_net_energy() const { return energy_generated_J > 0; }

  // The wall's theory at its point along its normal (docs/haptics.md; NaN: no wall, or the point
  // is out of reach).
  double handle_damping_Ns_per_m = std::numeric_limits<double>::quiet_NaN();          // b
  double colgate_stiffness_limit_N_per_m = std::numeric_limits<double>::quiet_NaN();  // 2 (b - |B|) / T
  /// Colgate and Schenkel's condition b > K T / 2 + |B| holds (empty: not known).
  std::optional<bool> passive;
  /// The linearised sampled contact's largest stable K for this B [N/m] (infinity: stable up to
  /// kLargestStiffnessSearched), and its slowest motion's decay rate at this K [1/s].
  double stability_limit_N_per_m = std::numeric_limits<double>::quiet_NaN();
  double predicted_decay_per_s = std::numeric_limits<double>::quiet_NaN();
  /// With plant.transmission: the cable's stiffness at the handle along the normal
  /// (handle_cable_stiffness) [N/m], and the static stiffness the hand feels of this wall: K when
  /// the wall reads the arm (or there is no cable), K in series with the cable when it reads the
  /// motor [N/m].
  double cable_stiffness_N_per_m = std::numeric_limits<double>::quiet_NaN();
  double felt_stiffness_N_per_m = std::numeric_limits<double>::quiet_NaN();

  /// The run's own verdict on its oscillation, from the holds of the push (HoldJudge).
  HoldJudge::Verdict oscillation;
  /// The contact stopped oscillating in every hold that could be judged (empty: none could).
  std::optional<bool> stable() const {
    return oscillation.judged ? std::optional<bool>(oscillation.stable) : std::nullopt;
  }
};

struct RunOutcome {
  bool ok = true;
  std::string error;      // why it failed or stopped, with the time
  int interrupted_by = 0;  // the signal that stopped it at the end of a tick (ok is then false)
  long steps = 0;     // control ticks completed (integration intervals)
  double simulated_s = 0;
  TrackingMetrics metrics;
  ContactMetrics contact;
  long right_hand_side_evaluations = 0;
  double constraint_violation_m = 0;  // a constraint-based plant's (MuJoCo) largest loop-closure error
  /// With plant.transmission: the cable's modes at the initial pose (sim/transmission.hpp), the
  /// RK4 substeps they needed, and the largest twist |φ − θ| reached.
  struct Transmission {
    Eigen::Vector3d natural_frequencies_hz = Eigen::Vector3d::Zero();
    int substeps = 0;
    double max_twist_rad = 0;
    double grip_torque_Nm = 0;  // infinite: no pretension given
    Eigen::Vector3d stiffness = Eigen::Vector3d::Zero();  // k [N·m/rad], as given or from the cable
    double slip_time_s = 0, first_slip_s = 0, max_slip_rad = 0;  // first_slip_s NaN: none
  };
  std::optional<Transmission> transmission;
  /// With controller.passivity: the observer's energy over the run [J] (its least value, and at
  /// the end), the ticks at which the controller added damping, and the most it added [N·s/m].
  struct Passivity {
    double min_energy_J = 0, final_energy_J = 0, max_damping_Ns_per_m = 0;
    long active_ticks = 0;
  };
  std::optional<Passivity> passivity;
  /// "ok", "failed" or "interrupted" (summary.json's status).
  const char* status() const { return interrupted_by ? "interrupted" : ok ? "ok" : "failed"; }
};

/// Most control ticks a run may have (11.6 days at 1 kHz); a duration beyond is a typo.
inline constexpr double kMaxTicks = 1e9;

/// The number of control periods in the duration. InputError when it is not a positive whole
/// number of periods, or more than kMaxTicks (saying how many it would be).
long tick_count(const Scenario& scenario);

enum class TrajectoryCheck {
  every_tick,  // also the desired motion at every control tick (validate, a sweep's points)
  none,        // the run checks each tick as it reaches it (run: no cost before it starts)
};

/// What keeps a scenario from running: the duration (tick_count), the initial pose if it is
/// unreachable or singular, a cable too stiff to integrate (run_cost), and (every_tick) the first control tick at which the desired motion
/// is (naming the time and the point). `progress`, if set, gets the fraction of ticks checked.
std::vector<std::string> scenario_problems(const Scenario& scenario, TrajectoryCheck check = TrajectoryCheck::every_tick,
                                           const std::function<void(double)>& progress = {});

/// What a run costs, known before it starts.
struct RunCost {
  long ticks = 0;            // control ticks
  double substeps = 1;       // the cable's RK4 substeps a tick (1 without a cable)
  double expected_wall_s = 0;  // on one core of the 2-core machine the figures were measured on
};

/// Cable substeps a tick past which a run is warned of, with its expected wall time: a 32 kHz
/// mode at 1 ms, some 45 times a real capstan's.
inline constexpr double kWarnCableSubsteps = 1000;

/// The cost of the scenario's run: ticks × (the tick's own work + substeps × an RK4 substep of the
/// cable plant), from measurements (docs/performance.md). InputError as tick_count, or when the
/// cable would need more than kMaxCableSubsteps a tick (transmission_substeps).
RunCost run_cost(const Scenario& scenario);

/// "plant.transmission.stiffness: 3000 RK4 substeps a tick ... expected wall time 2 h" past
/// kWarnCableSubsteps, else nothing.
std::optional<std::string> run_cost_warning(const Scenario& scenario);

/// Throws InputError (InputProblems for several) if scenario_problems finds any.
void check_scenario(const Scenario& scenario);

/// Runs the closed loop. Failures during the run (singularity, divergence) end it early with
/// ok = false and the reason; rows computed so far have gone to `sink` (may be null). A desired
/// motion that is out of reach or singular at a tick is bad input: InputError "trajectory: t = ...".
/// `progress`, if set, is called every 1000 ticks with the simulated time [s]. When `stop` is
/// set and becomes non-zero (a signal's number, see interrupt.hpp), the run ends after the
/// current tick with interrupted_by = that number.
RunOutcome simulate(const Scenario& scenario, LogSink* sink,
                    const std::function<void(double)>& progress = {},
                    const std::atomic<int>* stop = nullptr);

}  // namespace delta
