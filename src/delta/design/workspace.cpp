#include "delta/design/workspace.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <thread>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "delta/io/csv.hpp"
#include "delta/model/dynamics.hpp"
#include "delta/errors.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/model/kinematics.hpp"
#include "delta/io/output_files.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/io/threads.hpp"

namespace delta {

namespace {

// A map holds every point in memory (a WorkspacePoint and a distance each) before it writes them.
constexpr std::size_t kMaxWorkspacePoints = 20000000;
constexpr double kBytesPerPoint = sizeof(WorkspacePoint) + sizeof(double);

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const std::vector<std::string>& workspace_columns() {
  static const std::vector<std::string> columns = {
      "x", "y", "z", "reachable", "theta1", "theta2", "theta3", "parallel_margin", "serial_margin",
      "jacobian_condition", "isotropic_force_N", "isotropic_force_with_gravity_N", "apparent_mass_min_kg",
      "apparent_mass_max_kg", "undetected_motion_m", "gravity_torque_Nm1", "gravity_torque_Nm2", "gravity_torque_Nm3"};
  return columns;
}

// A point out of reach: reachable false, NaN but for the position.
WorkspacePoint unreachable_point(const Eigen::Vector3d& position) {
  WorkspacePoint p;
  p.position = position;
  p.theta.setConstant(kNaN);
  for (double* v : {&p.parallel_margin, &p.serial_margin, &p.jacobian_condition, &p.isotropic_force,
                    &p.isotropic_force_with_gravity, &p.apparent_mass_min, &p.apparent_mass_max, &p.undetected_motion}) {
    *v = kNaN;
  }
  p.gravity_torque.setConstant(kNaN);
  return p;
}

}  // namespace

WorkspacePoint workspace_point(const LoadedConfig& config, const Eigen::Vector3d& position) {
  const Plant& plant = config.scenario.plant;
  const Geometry& geometry = plant.model.geometry;
  WorkspacePoint p;
  p.position = position;
  // Out of reach is the common case over a box: found without an exception (nor an allocation).
  if (solve_inverse_kinematics(geometry, position, p.theta) >= 0) return unreachable_point(position);
  ChainState chain;
  try {
    chain = evaluate_chain(geometry, p.theta);
  } catch (const KinematicError&) {  // singular
    return unreachable_point(position);
  }
  p.reachable = true;
  p.parallel_margin = chain.parallel_measure;
  p.serial_margin = chain.serial_measure;
  const Eigen::Matrix3d& j = chain.jacobian;  // Ṗ = J θ̇
  const Eigen::Vector3d sigma = Eigen::JacobiSVD<Eigen::Matrix3d>(j).singularValues();
  p.jacobian_condition = sigma[0] / sigma[2];
  // τ = Jᵀ F: motor i carries J e_i · F, at most ‖J e_i‖ |F|.
  p.gravity_torque = gravity_torque(plant.model, chain);
  const Eigen::Vector3d& limit = plant.actuator.torque_limit;
  p.isotropic_force = std::numeric_limits<double>::infinity();
  p.isotropic_force_with_gravity = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double reach = j.col(i).norm();
    p.isotropic_force = std::min(p.isotropic_force, limit[i] / reach);
    p.isotropic_force_with_gravity =
        std::min(p.isotropic_force_with_gravity, std::max(limit[i] - std::abs(p.gravity_torque[i]), 0.0) / reach);
  }
  // Λ = J⁻ᵀ M J⁻¹: T = ½ θ̇ᵀ M θ̇ = ½ Ṗᵀ Λ Ṗ.
  const Eigen::Matrix3d m = mass_matrix(plant.model, chain) + plant.actuator.rotor_inertia.asDiagonal().toDenseMatrix();
  const Eigen::Matrix3d j_inverse = j.inverse();
  const Eigen::Matrix3d lambda = j_inverse.transpose() * m * j_inverse;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(0.5 * (lambda + lambda.transpose()));
  p.apparent_mass_min = eigen.eigenvalues()[0];
  p.apparent_mass_max = eigen.eigenvalues()[2];
  const long counts = config.scenario.sensors.encoder_counts_per_rev;
  // The joint angles that read the same counts fill a cube of side q; the handle positions they
  // give, J times the cube (to first order), a parallelepiped whose diameter is the longest
  // motion no count sees: q max ‖J s‖ over the cube's diagonals s in {±1}³ (between
  // sqrt(trace JᵀJ) q and sqrt(3) sigma_max q).
  double diagonal = 0;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d s((corner & 1) ? 1.0 : -1.0, (corner & 2) ? 1.0 : -1.0, (corner & 4) ? 1.0 : -1.0);
    diagonal = std::max(diagonal, (j * s).norm());
  }
  p.undetected_motion = counts > 0 ? diagonal * 2.0 * std::numbers::pi / static_cast<double>(counts) : kNaN;
  return p;
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> reach_bounds(const LoadedConfig& config, double min_theta_deg,
                                                         double max_theta_deg) {
  const Geometry& geometry = config.scenario.plant.model.geometry;
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d high = -low;
  const int steps = static_cast<int>(std::ceil((max_theta_deg - min_theta_deg) / 10.0)) + 1;  // <= 10° apart
  const double step = (max_theta_deg - min_theta_deg) / (steps - 1) * kDegree;
  for (int a = 0; a < steps; ++a) {
    for (int b = 0; b < steps; ++b) {
      for (int c = 0; c < steps; ++c) {
        const Eigen::Vector3d theta = Eigen::Vector3d(a, b, c) * step + Eigen::Vector3d::Constant(min_theta_deg * kDegree);
        try {
          const Eigen::Vector3d p = evaluate_chain(geometry, theta).position;
          low = low.cwiseMin(p);
          high = high.cwiseMax(p);
        } catch (const KinematicError&) {
        }
      }
    }
  }
  if (!(low.array() < high.array()).all()) throw InputError(config.source + ": workspace: no joint angles reach a pose");
  return {low, high};
}

namespace {

// Squared distance [m²] from each cell of a grid to the nearest "bad" cell (0 there), exactly, by
// Felzenszwalb and Huttenlocher's separable transform (one lower envelope of parabolas per line).
// Cells just outside the grid count as bad along the axes that have more than one point.
class DistanceTransform {
 public:
  DistanceTransform(const Eigen::Vector3i& counts, const Eigen::Vector3d& step) : counts_(counts), step_(step) {}

  void run(std::vector<double>& f) const {
    for (int axis = 0; axis < 3; ++axis) {
      if (counts_[axis] < 2) continue;
      const int n = counts_[axis];
      std::vector<double> line(static_cast<std::size_t>(n) + 2), out(line.size());
      const Eigen::Vector3i stride(counts_[1] * counts_[2], counts_[2], 1);
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      for (int i = 0; i < counts_[a]; ++i) {
        for (int j = 0; j < counts_[b]; ++j) {
          const long base = static_cast<long>(i) * stride[a] + static_cast<long>(j) * stride[b];
          line.front() = line.back() = 0.0;  // outside the grid
          for (int k = 0; k < n; ++k) line[static_cast<std::size_t>(k) + 1] = f[static_cast<std::size_t>(base + k * stride[axis])];
          transform_line(line, step_[axis] * step_[axis], out);
          for (int k = 0; k < n; ++k) f[static_cast<std::size_t>(base + k * stride[axis])] = out[static_cast<std::size_t>(k) + 1];
        }
      }
    }
  }

 private:
  // out[q] = min_p (f[p] + w (q - p)²), w the squared spacing.
  static void transform_line(const std::vector<double>& f, double w, std::vector<double>& out) {
    const std::size_t n = f.size();
    std::vector<std::size_t> v(n);
    std::vector<double> z(n + 1);
    std::size_t k = 0;
    const double inf = std::numeric_limits<double>::infinity();
    while (k < n && !std::isfinite(f[k])) ++k;  // the first finite cell (there is one: the ends)
    v[0] = k;
    z[0] = -inf;
    z[1] = inf;
    std::size_t top = 0;
    auto meet = [&](std::size_t q, std::size_t p) {
      const double dq = static_cast<double>(q), dp = static_cast<double>(p);
      return ((f[q] + w * dq * dq) - (f[p] + w * dp * dp)) / (2 * w * (dq - dp));
    };
    for (std::size_t q = k + 1; q < n; ++q) {
      if (!std::isfinite(f[q])) continue;
      double x = meet(q, v[top]);
      while (x <= z[top]) {
        --top;
        x = meet(q, v[top]);
      }
      ++top;
      v[top] = q;
      z[top] = x;
      z[top + 1] = inf;
    }
    std::size_t j = 0;
    for (std::size_t q = 0; q < n; ++q) {
      while (z[j + 1] < static_cast<double>(q)) ++j;
      const double d = static_cast<double>(q) - static_cast<double>(v[j]);
      out[q] = w * d * d + f[v[j]];
    }
  }

  Eigen::Vector3i counts_;
  Eigen::Vector3d step_;
};

}  // namespace

// The grid a request asks for (checked: the torque limit set, the grid's size, the joint range,
// the box), at most kMaxWorkspacePoints points.
struct WorkspaceGrid {
  Eigen::Vector3d low, high;  // [m], the first and the last point
  Eigen::Vector3i counts;     // points per axis
  Eigen::Vector3d step;       // [m]
  std::size_t total = 0;
};

WorkspaceGrid workspace_grid(const LoadedConfig& config, const WorkspaceRequest& request) {
  WorkspaceGrid grid;
  if (!config.scenario.plant.actuator.torque_limit.allFinite()) {
    throw InputError(config.source + ": workspace: plant.actuator.torque_limit is not set; the force columns need the motors' "
                     "torque limits [N*m] (e.g. --set plant.actuator.torque_limit=2)");
  }
  if (request.grid < 2 || request.grid > 1000) throw InputError("workspace: --grid " + std::to_string(request.grid) + ": expected 2 to 1000");
  if (!(request.min_theta_deg < request.max_theta_deg) || request.min_theta_deg < -180 || request.max_theta_deg > 180) {
    throw InputError("workspace: --joint-range " + format_number(request.min_theta_deg) + "," + format_number(request.max_theta_deg) +
                     ": expected MIN,MAX in degrees, -180 <= MIN < MAX <= 180");
  }
  if (request.bounds) {
    std::tie(grid.low, grid.high) = *request.bounds;
    if (!(grid.low.array() < grid.high.array()).all()) {
      throw InputError("workspace: --low " + format_number(grid.low.x()) + "," + format_number(grid.low.y()) + "," +
                       format_number(grid.low.z()) + " must be below --high on every axis");
    }
  } else {
    std::tie(grid.low, grid.high) = reach_bounds(config, request.min_theta_deg, request.max_theta_deg);
  }
  Eigen::Vector3i& counts = grid.counts;
  counts = Eigen::Vector3i::Constant(request.grid);
  if (request.step_m) {
    const double step = *request.step_m;
    for (int axis = 0; axis < 3; ++axis) {
      const double points = std::floor((grid.high[axis] - grid.low[axis]) / step + 1e-9) + 1;
      if (!(step > 0) || !(points <= 1000)) {
        throw InputError("workspace: --step " + format_number(step) + ": expected a positive spacing [m] that gives at most 1000 "
                         "points per axis (the box is " + format_number(grid.high[axis] - grid.low[axis], 4) + " m along " +
                         std::string(1, "xyz"[axis]) + ")");
      }
      counts[axis] = static_cast<int>(points);
      grid.high[axis] = grid.low[axis] + (points - 1) * step;  // the grid's last point
    }
  }
  if (request.slice) {
    const auto [axis, value] = *request.slice;
    grid.low[axis] = grid.high[axis] = value;
    counts[axis] = 1;
  }
  grid.step = (grid.high - grid.low).cwiseQuotient((counts.array() - 1).max(1).cast<double>().matrix());
  grid.total = static_cast<std::size_t>(counts[0]) * static_cast<std::size_t>(counts[1]) * static_cast<std::size_t>(counts[2]);

  const std::size_t total = grid.total;
  if (total > kMaxWorkspacePoints) {
    throw InputError("workspace: the grid has " + std::to_string(counts[0]) + " x " + std::to_string(counts[1]) + " x " +
                     std::to_string(counts[2]) + " = " + std::to_string(total) + " points (about " +
                     format_bytes(static_cast<double>(total) * kBytesPerPoint) + " of memory); at most " +
                     std::to_string(kMaxWorkspacePoints) + " are mapped at once: a coarser --grid or --step, or a --slice");
  }
  return grid;
}

// Every grid point, computed by `jobs` threads taking x planes in turn (workspace_point allocates
// nothing); stops early at an interrupt (the caller checks).
std::vector<WorkspacePoint> map_points(const LoadedConfig& config, const WorkspaceRequest& request, const WorkspaceGrid& grid,
                                       int jobs) {
  const Eigen::Vector3i& counts = grid.counts;
  const Eigen::Vector3d& step = grid.step;
  std::vector<WorkspacePoint> points(grid.total);
  const std::size_t plane = static_cast<std::size_t>(counts[1]) * static_cast<std::size_t>(counts[2]);
  // A plane of the grid an item; a line of it is at most 1000 points, well under a second, so a
  // signal is answered between lines.
  parallel_for(static_cast<std::size_t>(counts[0]), jobs, [&](std::size_t plane_index) {
    const int i = static_cast<int>(plane_index);
    for (int j = 0; j < counts[1]; ++j) {
      if (interrupt_flag().load() != 0) return;
      for (int k = 0; k < counts[2]; ++k) {
        const Eigen::Vector3d position = grid.low + Eigen::Vector3d(i, j, k).cwiseProduct(step);
        WorkspacePoint& p = points[static_cast<std::size_t>(i) * plane + static_cast<std::size_t>(j * counts[2] + k)];
        p = workspace_point(config, position);
        if (p.reachable && ((p.theta.array() < request.min_theta_deg * kDegree).any() ||
                            (p.theta.array() > request.max_theta_deg * kDegree).any())) {
          p = unreachable_point(position);  // outside the joints' range
        }
      }
    }
  });
  return points;
}

WorkspaceOutcome map_workspace(const LoadedConfig& config, const WorkspaceRequest& request, const std::filesystem::path& out) {
  const auto start = std::chrono::steady_clock::now();
  const WorkspaceGrid grid = workspace_grid(config, request);
  WorkspaceOutcome outcome;
  outcome.low = grid.low;
  outcome.high = grid.high;
  const Eigen::Vector3i& counts = grid.counts;
  const Eigen::Vector3d& step = grid.step;
  const std::size_t total = grid.total;
  // The outputs' folder before the work: a folder that cannot be written fails now, not after it.
  // Both files are written into a staging folder and swapped in together (as a run's are).
  StagedFolder folder(out, LockWait::fail, {"workspace.csv", "workspace-summary.json"});
  outcome.csv_file = folder.folder() / "workspace.csv";
  outcome.summary_file = folder.folder() / "workspace-summary.json";

  const int jobs = worker_count(request.jobs, static_cast<std::size_t>(counts[0]));
  const std::vector<WorkspacePoint> points = map_points(config, request, grid, jobs);
  throw_if_interrupted("workspace");

  CsvWriter writer(folder.staging() / "workspace.csv", workspace_columns(), outcome.csv_file.string(), CsvFormat{8, false});
  double cell = 1;
  for (int axis = 0; axis < 3; ++axis) cell *= counts[axis] > 1 ? step[axis] : 1.0;
  long strong = 0;
  nlohmann::json extremes = nlohmann::json::object();
  std::vector<double> low_values(workspace_columns().size(), std::numeric_limits<double>::infinity());
  std::vector<double> high_values(workspace_columns().size(), -std::numeric_limits<double>::infinity());
  std::vector<double> row(workspace_columns().size());
  // 0 where a point is out of reach or below the force threshold, ∞ where it qualifies.
  std::vector<double> distance(total, 0.0);
  for (std::size_t n = 0; n < total; ++n) {
    const WorkspacePoint& p = points[n];
    row = {p.position.x(), p.position.y(), p.position.z(), p.reachable ? 1.0 : 0.0, p.theta[0], p.theta[1], p.theta[2],
           p.parallel_margin, p.serial_margin, p.jacobian_condition, p.isotropic_force, p.isotropic_force_with_gravity,
           p.apparent_mass_min, p.apparent_mass_max, p.undetected_motion, p.gravity_torque[0], p.gravity_torque[1],
           p.gravity_torque[2]};
    writer.write_row(row.data(), row.size());
    ++outcome.points;
    if (!p.reachable) continue;
    ++outcome.reachable;
    const bool qualifies = !request.force_threshold || p.isotropic_force >= *request.force_threshold;
    if (request.force_threshold && qualifies) ++strong;
    if (qualifies) distance[n] = std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (std::isnan(row[c])) continue;
      low_values[c] = std::min(low_values[c], row[c]);
      high_values[c] = std::max(high_values[c], row[c]);
    }
  }
  writer.close();
  for (std::size_t c = 4; c < row.size(); ++c) {
    if (std::isfinite(low_values[c])) extremes[workspace_columns()[c]] = {low_values[c], high_values[c]};
  }
  // The largest ball (a disc in a slice) centred on a grid point with no disqualified grid point
  // inside: its radius is the distance to the nearest one (or to the grid's edge).
  DistanceTransform(counts, step).run(distance);
  const auto deepest = std::max_element(distance.begin(), distance.end());
  nlohmann::json inscribed = nullptr;
  if (*deepest > 0) {
    const std::size_t n = static_cast<std::size_t>(deepest - distance.begin());
    inscribed = {{"center_m", vector_json(points[n].position)}, {"radius_m", std::sqrt(*deepest)}};
  }

  nlohmann::json& s = outcome.summary;
  s["config_file"] = config.source;
  s["grid"] = {{"low_m", vector_json(outcome.low)}, {"high_m", vector_json(outcome.high)},
               {"points", {counts[0], counts[1], counts[2]}}, {"step_m", vector_json(step)}};
  s["joint_range_deg"] = {request.min_theta_deg, request.max_theta_deg};
  s["points"] = outcome.points;
  s["reachable_points"] = outcome.reachable;
  s[request.slice ? "reachable_area_m2" : "reachable_volume_m3"] = static_cast<double>(outcome.reachable) * cell;
  if (request.force_threshold) {
    s["force_threshold_N"] = *request.force_threshold;
    s[request.slice ? "area_above_threshold_m2" : "volume_above_threshold_m3"] = static_cast<double>(strong) * cell;
  }
  s[request.slice ? "inscribed_disc" : "inscribed_sphere"] = inscribed;
  s["extremes"] = extremes;
  outcome.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  s["threads"] = jobs;
  s["wall_time_s"] = outcome.wall_time_s;
  write_file_atomically(folder.staging() / "workspace-summary.json", s.dump(2) + "\n");
  throw_if_interrupted("workspace");
  folder.commit();
  return outcome;
}

}  // namespace delta
