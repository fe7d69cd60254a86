#pragma once
// Helpers shared by the tests: the default geometry, a grid over the paper's workspace, a log sink
// that keeps the rows.
#include <filesystem>
#include <numbers>
#include <vector>

#include <Eigen/Core>

#include "delta/model/dynamics.hpp"
#include "delta/model/geometry.hpp"
#include "delta/loop/simulation.hpp"

namespace delta::test {

/// The repository (for data/ and tests/data/).
inline const std::filesystem::path kSourceDir = DELTA_SOURCE_DIR;

inline Geometry default_geometry() { return make_geometry(GeometryParameters{}); }

/// Platform positions over a box around the paper's trajectory (x 0.16..0.24, |y|,|z| <= 0.09).
inline std::vector<Eigen::Vector3d> workspace_grid() {
  std::vector<Eigen::Vector3d> points;
  for (double x = 0.16; x <= 0.2401; x += 0.02) {
    for (double y = -0.09; y <= 0.0901; y += 0.03) {
      for (double z = -0.09; z <= 0.0901; z += 0.03) points.emplace_back(x, y, z);
    }
  }
  return points;
}

/// A joint rate and acceleration that vary with the grid point, for derivative tests.
inline Eigen::Vector3d test_rate(const Eigen::Vector3d& p) {
  return Eigen::Vector3d(0.7 + 10 * p.y(), -1.1 + 5 * p.z(), 0.4 - 3 * p.x());
}

/// Keeps every logged row in memory (the simulation's LogSink).
struct RecordingSink final : LogSink {
  std::vector<LogRow> rows;
  void write(const LogRow& row) override { rows.push_back(row); }
};

}  // namespace delta::test
