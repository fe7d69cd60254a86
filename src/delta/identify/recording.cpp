// A recording in a lab's own format (recording.hpp).
#include "delta/identify/recording.hpp"

#include <cmath>
#include <numbers>


namespace delta {

std::vector<std::string> recording_columns(const RecordingMap& map) {
  std::vector<std::string> columns;
  if (!map.time_column.empty()) columns.push_back(map.time_column);
  columns.insert(columns.end(), map.theta_columns.begin(), map.theta_columns.end());
  columns.insert(columns.end(), map.torque_columns.begin(), map.torque_columns.end());
  return columns;
}

std::array<double, 7> recording_row(const RecordingMap& map, const double* values, long row) {
  std::array<double, 7> out{};
  std::size_t c = 0;
  out[0] = map.time_column.empty() ? static_cast<double>(row) / map.rate_hz : values[c++] * map.seconds_per_unit;
  for (int i = 0; i < 3; ++i) {
    const double v = values[c++];
    double theta = v;
    if (map.theta_unit == RecordingMap::AngleUnit::deg) theta = v * std::numbers::pi / 180;
    if (map.theta_unit == RecordingMap::AngleUnit::counts) {
      theta = 2 * std::numbers::pi * (v - map.zero_counts[i]) / (map.counts_per_rev * map.theta_ratio[i]);
    }
    out[static_cast<std::size_t>(1 + i)] = map.zero_theta_rad[i] + map.theta_sign[i] * theta;
  }
  for (int i = 0; i < 3; ++i) {
    const double v = values[c++];
    double tau = v;
    if (map.torque_unit == RecordingMap::TorqueUnit::millinewton_metre) tau = 1e-3 * v;
    if (map.torque_unit == RecordingMap::TorqueUnit::ampere) tau = map.torque_ratio[i] * map.efficiency[i] * map.torque_constant[i] * v;
    out[static_cast<std::size_t>(4 + i)] = map.torque_sign[i] * tau - map.torque_offset_Nm[i];
  }
  return out;
}

}  // namespace delta
