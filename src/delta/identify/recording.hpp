#pragma once
// A recording in a lab's own format (identify --recording MAP.json): which columns hold the time,
// the joint angles and the torques, in which units, behind which reduction and signs, and how
// they become delta-sim's t [s], theta1..3 [rad] and tau1..3 [N·m] (docs/formats.md, "Recording
// maps"; schemas/recording.schema.json). The map file is read by read_recording_map
// (commands/identify_command.hpp); stamps with jitter and gaps are the log reader's
// (SamplingSurvey in identification_data.hpp).
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace delta {

struct RecordingMap {
  std::string source;  // the map's file, for messages
  // Time: a column in s, ms or us, or none and a rate [Hz] (a row per sample).
  std::string time_column;   // empty: rate_hz
  double seconds_per_unit = 1;
  double rate_hz = 0;
  // Joint angles: rad, deg, or motor-side encoder counts behind a reduction,
  // θ = zero_theta + sign·2π·(c − zero_counts)/(counts_per_rev·ratio).
  std::array<std::string, 3> theta_columns;
  enum class AngleUnit { rad, deg, counts } theta_unit = AngleUnit::rad;
  double counts_per_rev = 0;
  Eigen::Vector3d theta_ratio = Eigen::Vector3d::Ones(), theta_sign = Eigen::Vector3d::Ones();
  Eigen::Vector3d zero_counts = Eigen::Vector3d::Zero(), zero_theta_rad = Eigen::Vector3d::Zero();
  // Torques: N*m, mN*m, or motor current [A], τ = sign·ratio·efficiency·K_t·i − offset.
  std::array<std::string, 3> torque_columns;
  enum class TorqueUnit { newton_metre, millinewton_metre, ampere } torque_unit = TorqueUnit::newton_metre;
  Eigen::Vector3d torque_constant = Eigen::Vector3d::Zero();  // K_t [N·m/A], per joint
  Eigen::Vector3d torque_ratio = Eigen::Vector3d::Ones(), torque_sign = Eigen::Vector3d::Ones();
  Eigen::Vector3d efficiency = Eigen::Vector3d::Ones();      // of the reduction, in (0, 1]
  Eigen::Vector3d torque_offset_Nm = Eigen::Vector3d::Zero();  // joint-side bias removed [N·m]
};

/// The CSV columns a map reads, in the order recording_row expects them.
std::vector<std::string> recording_columns(const RecordingMap& map);

/// One recording row (values in recording_columns order; `row` counts from 0) as
/// t, theta1..3, tau1..3 in SI units.
std::array<double, 7> recording_row(const RecordingMap& map, const double* values, long row);

}  // namespace delta
