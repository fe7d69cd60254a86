// A recording in a lab's own format (recording.hpp).
#include "delta/identify/recording.hpp"

#include <cmath>
#include <numbers>
#include <utility>

#include "delta/errors.hpp"
#include "delta/number_text.hpp"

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

RecordingRows::RecordingRows(const RecordingMap& map, std::string source, std::vector<std::string> columns)
    : map_(map), source_(std::move(source)), columns_(std::move(columns)), scratch_(columns_.size()) {}

const std::array<double, 7>& RecordingRows::convert(const double* values, long row, long line) {
  const std::size_t first_theta = map_.time_column.empty() ? 0 : 1;
  const bool counts = map_.theta_unit == RecordingMap::AngleUnit::counts;
  std::copy(values, values + scratch_.size(), scratch_.begin());
  for (std::size_t i = 0; i < 3; ++i) {
    double& v = scratch_[first_theta + i];
    if (counts && !warned_fraction_ && std::abs(v - std::round(v)) > 1e-6) {
      warned_fraction_ = true;
      warnings_.push_back(source_ + ":" + std::to_string(line) + ": " + columns_[first_theta + i] + " = " + shortest_text(v) +
                          ": encoder counts are whole numbers (theta.unit \"counts\"); is the column already an angle "
                          "(theta.unit \"rad\" or \"deg\")?");
    }
    if (counts && map_.counter_bits > 0) {  // the step from the last row, taken modulo the counter's range
      const double range = std::ldexp(1.0, map_.counter_bits);
      if (row == 0) {
        unwrapped_previous_[i] = v;
      } else {
        unwrapped_previous_[i] += std::remainder(v - raw_before_[i], range);  // the step, in [-range/2, range/2]
      }
      v = unwrapped_previous_[i];
    }
  }
  if (map_.torque_unit == RecordingMap::TorqueUnit::ampere && !warned_current_) {
    for (std::size_t i = 0; i < 3; ++i) {
      const double current = scratch_[first_theta + 3 + i];
      if (std::abs(current) > kMaxPlausibleCurrent) {
        warned_current_ = true;
        warnings_.push_back(source_ + ":" + std::to_string(line) + ": " + columns_[first_theta + 3 + i] + " = " + shortest_text(current) +
                            " A: no haptic device's motor draws more than " + format_measurement(kMaxPlausibleCurrent) +
                            " A; are the currents in mA (torque.unit \"A\" reads amperes)?");
        break;
      }
    }
  }
  row_ = recording_row(map_, scratch_.data(), row);
  if (row > 0) {
    const double dt = row_[0] - previous_[0];
    for (std::size_t i = 0; i < 3; ++i) {
      const double step = row_[1 + i] - previous_[1 + i];
      // An angle beyond any physical value is the reader's to name (its plausible bound, 1e3 rad).
      const bool physical = std::abs(row_[1 + i]) <= 1e3 && std::abs(previous_[1 + i]) <= 1e3;
      if (physical && dt > 0 && std::abs(step) > kMaxRecordedJointSpeed * dt) {
        const std::string& column = columns_[first_theta + i];
        const double raw_step = values[first_theta + i] - raw_before_[i];  // in the file's own unit
        std::string message = source_ + ":" + std::to_string(line) + ": " + column + " steps by " + format_measurement(step) + " rad";
        if (counts) message += " (" + format_measurement(raw_step) + " counts)";
        message += " in " + format_measurement(dt) + " s from the row before, " + format_measurement(std::abs(step) / dt) +
                   " rad/s: no joint of a haptic device turns faster than " + format_measurement(kMaxRecordedJointSpeed) +
                   " rad/s; ";
        message += counts ? "a counter that wraps (theta.counter_bits, e.g. 16), a spike in the log, or wrong theta.counts_per_rev/ratio?"
                          : "a spike in the log, or a wrong theta.unit?";
        throw InputError(message);
      }
    }
  }
  previous_ = row_;
  for (std::size_t i = 0; i < 3; ++i) raw_before_[i] = values[first_theta + i];
  return row_;
}

void RecordingRows::check_rate(double median_spacing_s) const {
  if (!(median_spacing_s > 0)) return;
  const double rate = 1 / median_spacing_s;
  if (rate >= kMinRecordingRate_hz && rate <= kMaxRecordingRate_hz) return;
  std::string message = source_ + ": ";
  if (map_.time_column.empty()) {
    message += "time.rate_hz = " + shortest_text(map_.rate_hz) + ": a recording is sampled at " + format_measurement(kMinRecordingRate_hz) +
               " Hz to " + format_measurement(kMaxRecordingRate_hz) + " Hz (a haptic log at 100 Hz to 100 kHz)";
    throw InputError(message);
  }
  const char* unit = map_.seconds_per_unit == 1e-3 ? "ms" : map_.seconds_per_unit == 1e-6 ? "us" : "s";
  message += "the stamps of " + columns_.front() + " read in " + unit + " (time.unit \"" + unit + "\") are " +
             format_measurement(median_spacing_s) + " s apart: a " + format_measurement(rate) +
             " Hz recording, and no recording is sampled below " + format_measurement(kMinRecordingRate_hz) + " Hz or above " +
             format_measurement(kMaxRecordingRate_hz) + " Hz";
  // The unit that makes it a haptic log's rate (100 Hz to 100 kHz).
  const std::pair<const char*, double> units[] = {{"s", 1.0}, {"ms", 1e-3}, {"us", 1e-6}};
  for (const auto& [name, seconds] : units) {
    const double meant = rate * map_.seconds_per_unit / seconds;
    if (meant >= 100 && meant <= 1e5 && seconds != map_.seconds_per_unit) {
      message += "; " + format_measurement(meant) + " Hz if the stamps are in " + name + " (time.unit \"" + name + "\")";
      break;
    }
  }
  throw InputError(message);
}

}  // namespace delta
