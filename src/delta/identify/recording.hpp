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
  int counter_bits = 0;  // counts from a counter of this many bits that wraps (0: it does not); unwrapped
  // Torques: N*m, mN*m, or motor current [A], τ = sign·ratio·efficiency·K_t·i − offset.
  std::array<std::string, 3> torque_columns;
  enum class TorqueUnit { newton_metre, millinewton_metre, ampere } torque_unit = TorqueUnit::newton_metre;
  Eigen::Vector3d torque_constant = Eigen::Vector3d::Zero();  // K_t [N·m/A], per joint
  Eigen::Vector3d torque_ratio = Eigen::Vector3d::Ones(), torque_sign = Eigen::Vector3d::Ones();
  Eigen::Vector3d efficiency = Eigen::Vector3d::Ones();      // of the reduction, in (0, 1]
  Eigen::Vector3d torque_offset_Nm = Eigen::Vector3d::Zero();  // joint-side bias removed [N·m]
};

/// Most a joint may turn between two rows of a recording [rad/s]: 100 rad/s (about 950 rpm at the
/// arm) is far beyond any haptic device's joint. A step past it is a counter that wrapped, a spike
/// or a wrong unit, never motion.
inline constexpr double kMaxRecordedJointSpeed = 100;

/// Motor currents past this [A] are warned of: no haptic device's motor draws 100 A.
inline constexpr double kMaxPlausibleCurrent = 100;

/// The rates a recording may be sampled at [Hz]: a period beyond these is a wrong time unit or
/// rate (refused, naming the unit that would fit); a haptic log is sampled at 100 Hz to 100 kHz.
inline constexpr double kMinRecordingRate_hz = 10, kMaxRecordingRate_hz = 1e6;

/// The CSV columns a map reads, in the order recording_row expects them.
std::vector<std::string> recording_columns(const RecordingMap& map);

/// One recording row (values in recording_columns order; `row` counts from 0) as
/// t, theta1..3, tau1..3 in SI units.
std::array<double, 7> recording_row(const RecordingMap& map, const double* values, long row);

/// A recording read row by row as the logger wrote it: counters unwrapped (counter_bits), each
/// row converted (recording_row), and what no device can record refused or warned of, naming the
/// line, the column and the value.
class RecordingRows {
 public:
  /// `source` names the file, `columns` are the file's names of recording_columns (shown as they are).
  RecordingRows(const RecordingMap& map, std::string source, std::vector<std::string> columns);

  /// Row `row` (from 0, at file line `line`) in SI units. InputError for a joint step no device
  /// makes in one sample (the speed it implies past kMaxRecordedJointSpeed).
  const std::array<double, 7>& convert(const double* values, long row, long line);

  /// After the last row: InputError when the rows' spacing is a rate no recording has (a wrong
  /// time.unit or time.rate_hz), naming the unit or rate that fits. `median_spacing_s` is of the stamps.
  void check_rate(double median_spacing_s) const;

  /// Warnings (each once): fractional encoder counts, currents past kMaxPlausibleCurrent.
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  const RecordingMap& map_;
  std::string source_;
  std::vector<std::string> columns_;
  std::array<double, 7> row_{}, previous_{};
  std::array<double, 3> raw_before_{};          // the angle columns of the row before, as read
  std::array<double, 3> unwrapped_previous_{};  // the same, a counter's unwrapped
  std::vector<double> scratch_;
  bool warned_fraction_ = false, warned_current_ = false;
  std::vector<std::string> warnings_;
};

}  // namespace delta
