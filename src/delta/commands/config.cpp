#include "delta/commands/config.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <fstream>
#include <numbers>
#include <sstream>

#include <Eigen/Cholesky>

#include "delta/io/csv.hpp"
#include "delta/errors.hpp"
#include "delta/io/input_files.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/io/json_text.hpp"
#include "delta/commands/plausibility.hpp"
#include "delta/io/schemas.hpp"

namespace delta {

namespace {

#ifdef DELTA_HAVE_MUJOCO
constexpr bool kHaveMujoco = true;
#else
constexpr bool kHaveMujoco = false;
#endif

GeometryParameters read_geometry(JsonReader reader) {
  GeometryParameters g;
  g.base_radius = reader.number("base_radius", g.base_radius, Range::positive());
  g.platform_radius = reader.number("platform_radius", g.platform_radius, Range::positive());
  g.disk_radius = reader.number("disk_radius", g.disk_radius, Range::positive());
  g.rod_length = reader.number("rod_length", g.rod_length, Range::positive());
  g.rod_spacing = reader.number("rod_spacing", g.rod_spacing, Range::positive());
  const Eigen::Vector3d angles = reader.vector3(
      "arm_angles_deg", Eigen::Vector3d(g.arm_angles_deg[0], g.arm_angles_deg[1], g.arm_angles_deg[2]),
      Range::closed(-360.0, 360.0));
  for (int i = 0; i < 3; ++i) g.arm_angles_deg[i] = angles[i];
  if (!(g.platform_radius < g.base_radius)) {
    reader.fail_value("platform_radius", g.platform_radius,
                      "must be smaller than geometry.base_radius = " + format_number(g.base_radius));
  }
  reader.finish();
  return g;
}

MassProperties read_masses(JsonReader reader, const MassProperties& fallback) {
  MassProperties m;
  m.platform = reader.number("platform", fallback.platform, Range::non_negative());
  m.long_rod = reader.number("long_rod", fallback.long_rod, Range::non_negative());
  m.short_rod = reader.number("short_rod", fallback.short_rod, Range::non_negative());
  m.half_disk = reader.number("half_disk", fallback.half_disk, Range::non_negative());
  reader.finish();
  return m;
}

// `rod_split`: a number α for both splits, or {"inertial": α_I, "gravity": α_G}.
RodSplit read_rod_split(JsonReader& parent, const RodSplit& fallback) {
  const Range unit = Range::closed(0.0, 1.0);
  if (parent.has("rod_split") && !parent.raw("rod_split")->is_object()) {
    const double alpha = parent.number("rod_split", fallback.inertial, unit);
    return {alpha, alpha};
  }
  JsonReader reader = parent.object("rod_split");
  RodSplit split;
  split.inertial = reader.number("inertial", fallback.inertial, unit);
  split.gravity = reader.number("gravity", fallback.gravity, unit);
  reader.finish();
  return split;
}

DiskOverrides read_disk(JsonReader& reader, const DiskOverrides& fallback) {
  DiskOverrides disk = fallback;
  if (auto centroid = reader.optional_number("disk_centroid", Range::non_negative())) disk.centroid = centroid;
  if (auto inertia = reader.optional_number("disk_inertia", Range::non_negative())) disk.inertia = inertia;
  return disk;
}

struct ModelDescription {
  std::string type;  // "lumped" | "rigid"
  MassProperties masses;
  RodSplit split;
  DiskOverrides disk;
};

DynamicModel build_model(const Geometry& geometry, double gravity, const ModelDescription& d) {
  DynamicModel model;
  model.geometry = geometry;
  model.gravity = gravity;
  model.parameters = d.type == "rigid" ? rigid_parameters(geometry, d.masses, d.disk)
                                       : lumped_parameters(geometry, d.masses, d.split, d.disk);
  return model;
}

// Shared by plant and controller.model: masses, rod_split (lumped only), disk overrides.
ModelDescription read_model_description(JsonReader& reader, const std::string& type,
                                        const ModelDescription& fallback) {
  ModelDescription d;
  d.type = type;
  d.masses = read_masses(reader.object("masses"), fallback.masses);
  if (type == "lumped") {
    d.split = read_rod_split(reader, fallback.split);
  } else if (reader.has("rod_split")) {
    reader.fail("rod_split", "only a lumped model has a rod split (" + reader.path() +
                                 " is " + type + ")");
  }
  d.disk = read_disk(reader, fallback.disk);
  return d;
}

ActuatorParameters read_actuator(JsonReader reader) {
  ActuatorParameters a;
  const Eigen::Vector3d rotor =
      reader.vector3("rotor_inertia", Eigen::Vector3d::Zero(), Range::non_negative(), true);
  const Eigen::Vector3d ratio =
      reader.vector3("gear_ratio", Eigen::Vector3d::Ones(), Range::positive(), true);
  a.rotor_inertia = rotor.cwiseProduct(ratio.cwiseAbs2());
  a.gear_ratio = ratio;
  a.viscous_friction =
      reader.vector3("viscous_friction", Eigen::Vector3d::Zero(), Range::non_negative(), true);
  a.coulomb_friction =
      reader.vector3("coulomb_friction", Eigen::Vector3d::Zero(), Range::non_negative(), true);
  a.coulomb_velocity = reader.number("coulomb_velocity", a.coulomb_velocity, Range::positive());
  if (reader.has("torque_limit")) {
    a.torque_limit = reader.vector3("torque_limit", a.torque_limit, Range::positive(), true);
  } else {
    reader.raw("torque_limit");
  }
  reader.finish();
  return a;
}

IntegratorSettings read_integrator(JsonReader reader) {
  IntegratorSettings s;
  const std::string method = reader.text("method", "rk4", {"rk4", "dopri5", "rkf78"});
  s.method = method == "rk4" ? IntegratorMethod::rk4
             : method == "rkf78" ? IntegratorMethod::rkf78
                                 : IntegratorMethod::dopri5;
  const Range tolerance{0.0, 1e-2, true, false};
  s.absolute_tolerance = reader.number("abs_tol", s.absolute_tolerance, tolerance);
  s.relative_tolerance = reader.number("rel_tol", s.relative_tolerance, tolerance);
  s.substeps = static_cast<int>(reader.integer("substeps", s.substeps, Range::closed(1, 100000)));
  reader.finish();
  return s;
}

MujocoSettings read_mujoco(JsonReader reader) {
  MujocoSettings s;
  s.timestep_s = reader.number("timestep", s.timestep_s, Range{0.0, 0.01, true, false});
  const std::vector<double> solref =
      reader.numbers("solref", {s.solref_timeconst_s, s.solref_dampratio}, Range::positive());
  s.solref_timeconst_s = solref[0];
  s.solref_dampratio = solref[1];
  const std::vector<double> solimp =
      reader.numbers("solimp", std::vector<double>(s.solimp.begin(), s.solimp.end()), Range::positive());
  std::copy(solimp.begin(), solimp.end(), s.solimp.begin());
  s.integrator = reader.text("integrator", s.integrator, {"RK4", "Euler"});
  reader.finish();
  return s;
}

std::filesystem::path resolve_file(const std::filesystem::path& base, const std::string& name) {
  const std::filesystem::path path(name);
  return path.is_absolute() ? path : base / path;
}

std::shared_ptr<const Trajectory> read_trajectory(JsonReader reader, const std::filesystem::path& base,
                                                  std::vector<std::filesystem::path>& input_files) {
  const std::string type =
      reader.text("type", "sinusoid", {"sinusoid", "chirp", "point_to_point", "fourier", "csv"});
  std::shared_ptr<const Trajectory> trajectory;
  if (type == "sinusoid") {
    const Eigen::Vector3d center = reader.vector3("center", Eigen::Vector3d(0.2, 0.0, 0.0));
    const Eigen::Vector3d amplitude = reader.vector3("amplitude", Eigen::Vector3d(0.0, 0.08, 0.08));
    const Eigen::Vector3d frequency =
        reader.vector3("frequency_hz", Eigen::Vector3d(0.0, 0.5, 1.0), Range::non_negative());
    const Eigen::Vector3d phase = reader.vector3("phase_deg", Eigen::Vector3d(0.0, 90.0, 0.0));
    trajectory = std::make_shared<SinusoidTrajectory>(center, amplitude, frequency, phase);
  } else if (type == "chirp") {
    const Eigen::Vector3d center = reader.vector3("center", Eigen::Vector3d(0.2, 0.0, 0.0));
    const Eigen::Vector3d amplitude = reader.vector3("amplitude", Eigen::Vector3d(0.003, 0.0, 0.0));
    const double start = reader.number("start_hz", 0.1, Range::positive());
    const double end = reader.number("end_hz", 30.0, Range::positive());
    const double sweep_time = reader.number("sweep_time", 20.0, Range::non_negative());
    const double ramp = reader.number("ramp_time", 1.0, Range::non_negative());
    const bool logarithmic = reader.text("sweep", "log", {"log", "linear"}) == "log";
    trajectory = std::make_shared<ChirpTrajectory>(center, amplitude, start, end, sweep_time, ramp, logarithmic);
  } else if (type == "point_to_point") {
    std::vector<Eigen::Vector3d> points = reader.vector3_list("points", 2);
    std::vector<double> durations;
    if (reader.has("durations") && reader.raw("durations")->is_number()) {
      durations.assign(points.size() - 1, reader.number("durations", 1.0, Range::positive()));
    } else {
      durations = reader.numbers("durations", Range::positive(), 1);
      if (durations.size() != points.size() - 1) {
        reader.fail("durations", "expected " + std::to_string(points.size() - 1) +
                                     " values (one per move between points), got " +
                                     std::to_string(durations.size()));
      }
    }
    const double start = reader.number("start_time", 0.0, Range::non_negative());
    trajectory = std::make_shared<PointToPointTrajectory>(std::move(points), std::move(durations), start);
  } else if (type == "fourier") {
    const double period = reader.required_number("period", Range::positive());
    const long harmonics = reader.integer("harmonics", 1, Range::closed(1, 100));
    const Eigen::Vector3d q0 = reader.vector3("q0", Eigen::Vector3d::Zero());
    Eigen::MatrixXd a = reader.matrix("a", 3, harmonics);
    Eigen::MatrixXd b = reader.matrix("b", 3, harmonics);
    trajectory = std::make_shared<FourierTrajectory>(period, q0, std::move(a), std::move(b));
  } else {  // csv
    const auto name = reader.optional_text("file");
    if (!name) reader.fail("file", "missing (expected the path of a CSV file with columns t,x,y,z)");
    const std::filesystem::path file = resolve_file(base, *name);
    const CsvTable table = read_csv(file, {"t", "x", "y", "z"});
    input_files.push_back(file);
    if (table.rows() < 2) throw InputError(file.string() + ": expected at least 2 samples, got " + std::to_string(table.rows()));
    require_increasing(table, "t");
    std::vector<Eigen::Vector3d> positions;
    for (std::size_t i = 0; i < table.rows(); ++i) {
      positions.emplace_back(table.column("x")[i], table.column("y")[i], table.column("z")[i]);
    }
    trajectory = std::make_shared<SplineTrajectory>(table.column("t"), std::move(positions), file.string());
  }
  reader.finish();
  return trajectory;
}

TorqueTable read_torque_table(const std::filesystem::path& file, double duration, double period) {
  const CsvTable table = read_csv(file, {"t", "tau1", "tau2", "tau3"});
  if (table.rows() < 1) throw InputError(file.string() + ": no torque samples");
  require_increasing(table, "t");
  TorqueTable torques;
  torques.source = file.string();
  torques.times_s = table.column("t");
  for (std::size_t i = 0; i < table.rows(); ++i) {
    torques.torques_Nm.emplace_back(table.column("tau1")[i], table.column("tau2")[i], table.column("tau3")[i]);
  }
  const double slack = 1e-9 + 1e-9 * duration;
  if (torques.times_s.front() > slack || torques.times_s.back() < duration - period - slack) {
    std::ostringstream message;
    message << file.string() << ": torques cover t in [" << torques.times_s.front() << ", "
            << torques.times_s.back() << "] s, the run needs [0, " << duration - period << "] s";
    throw InputError(message.str());
  }
  return torques;
}

void require_positive_definite(const DynamicModel& model, const std::string& what,
                               const std::string& source) {
  ChainState home;
  try {
    home = evaluate_chain(model.geometry, Eigen::Vector3d::Zero());
  } catch (const KinematicError& error) {
    throw InputError(source + ": geometry: the home pose theta = 0 is not usable: " + error.what());
  }
  if (mass_matrix(model, home).llt().info() != Eigen::Success) {
    throw InputError(source + ": " + what +
                     ": the mass matrix is not positive definite (are all the masses zero?)");
  }
}

}  // namespace

nlohmann::json read_json_file(const std::filesystem::path& file) {
  return parse_json_text(read_text_file(file), input_name(file));
}

namespace {

// Watches the parser's events: bounds the nesting (everything after the parser, from the schema
// check to printing a value, walks the document recursively) and refuses a key given twice in
// one object (the parser would keep the last silently). Keys are found in the text in the order
// the parser reports them, which gives their lines for the message.
class JsonGuard {
 public:
  JsonGuard(const std::string& text, const std::string& source) : text_(text), source_(source) {}

  bool operator()(int /*depth*/, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
        if (frames_.size() >= kMaxJsonDepth) {
          throw InputError(source_ + ": " + path() + ": nested deeper than " + std::to_string(kMaxJsonDepth) +
                           " levels (no delta-sim file is)");
        }
        frames_.push_back({event == Event::array_start, {}, 0, {}});
        break;
      case Event::key: {
        Frame& frame = frames_.back();
        frame.key = parsed.get<std::string>();
        const long line = key_line(frame.key);
        const auto [it, inserted] = frame.keys.emplace(frame.key, line);
        if (!inserted) {
          throw InputError(source_ + (line ? ":" + std::to_string(line) : "") + ": " + path() +
                           ": key given twice in one object" +
                           (it->second ? " (first at line " + std::to_string(it->second) + ")" : "") +
                           "; which value is meant?");
        }
        break;
      }
      case Event::value:
        if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
        break;
      case Event::object_end:
      case Event::array_end:
        frames_.pop_back();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool array = false;
    std::string key;  // the current key of an object
    long index = 0;   // elements seen so far of an array
    std::map<std::string, long> keys;  // key → line
  };

  // "controller.kp", "trajectory.points[3]": where the parser is.
  std::string path() const {
    std::string p;
    for (const Frame& frame : frames_) {
      if (frame.array) {
        p += "[" + std::to_string(std::max(frame.index - 1, 0L)) + "]";
      } else if (!frame.key.empty()) {
        p += (p.empty() ? "" : ".") + frame.key;
      }
    }
    return p.empty() ? "top level" : shown_text(p, 60);
  }

  // The line of the next `"key"` followed by ':' in the text (0 if not found as written, e.g. escaped).
  long key_line(const std::string& key) {
    const std::string token = nlohmann::json(key).dump();
    for (std::size_t at = text_.find(token, cursor_); at != std::string::npos; at = text_.find(token, at + 1)) {
      std::size_t after = at + token.size();
      while (after < text_.size() && std::isspace(static_cast<unsigned char>(text_[after]))) ++after;
      if (after < text_.size() && text_[after] == ':') {
        line_ += std::count(text_.begin() + static_cast<long>(cursor_), text_.begin() + static_cast<long>(at), '\n');
        cursor_ = at + token.size();
        return line_;
      }
    }
    return 0;
  }

  const std::string& text_;
  const std::string& source_;
  std::vector<Frame> frames_;
  std::size_t cursor_ = 0;
  long line_ = 1;
};

}  // namespace

nlohmann::json parse_json_text(const std::string& text, const std::string& source) {
  const std::string json = strip_json_extras(text, source);  // comments and trailing commas allowed
  try {
    return nlohmann::json::parse(json, JsonGuard(json, source));
  } catch (const nlohmann::json::parse_error& error) {
    throw InputError(source + ": malformed JSON " + describe_json_syntax_error(error.what()));
  } catch (const nlohmann::json::exception& error) {  // out_of_range: a number overflowing a double
    std::string what = error.what();
    const auto bracket = what.find("] ");
    if (what.rfind("[json.exception", 0) == 0 && bracket != std::string::npos) what = what.substr(bracket + 2);
    throw InputError(source + ": malformed JSON: " + what);
  }
}

void apply_override(nlohmann::json& document, const std::string& assignment) {
  const auto equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0) {
    throw InputError("--set " + shown_text(assignment) + ": expected KEY=VALUE, e.g. controller.kp=2500");
  }
  const std::string path = assignment.substr(0, equals);
  const std::string text = assignment.substr(equals + 1);
  const std::string where = "--set " + shown_text(assignment);
  nlohmann::json value;
  try {
    value = nlohmann::json::parse(text, JsonGuard(text, where));  // depth and duplicate keys checked
  } catch (const nlohmann::json::parse_error&) {
    value = text;  // a bare word: a string
  } catch (const nlohmann::json::out_of_range&) {
    throw InputError(where + ": a number out of the range of a double");
  }
  set_config_value(document, path, value, where);
}

namespace {

// JSON Merge Patch (RFC 7396), with one refinement: an object whose `type` differs from the
// `type` of the object there replaces it (a new kind of trajectory, controller or model has
// other keys, and the old kind's would be unknown to it).
void merge_patch(nlohmann::json& target, const nlohmann::json& patch) {
  if (!patch.is_object()) {
    target = patch;
    return;
  }
  const bool new_kind = target.is_object() && patch.contains("type") && target.contains("type") && patch["type"] != target["type"];
  if (!target.is_object() || new_kind) target = nlohmann::json::object();
  for (const auto& [key, value] : patch.items()) {
    if (value.is_null()) {
      target.erase(key);
    } else {
      merge_patch(target[key], value);
    }
  }
}

}  // namespace

void set_config_value(nlohmann::json& document, const std::string& path, const nlohmann::json& value,
                      const std::string& where) {
  if (static_cast<std::size_t>(std::count(path.begin(), path.end(), '.')) >= kMaxJsonDepth) {
    throw InputError(where + ": a key path of more than " + std::to_string(kMaxJsonDepth) +
                     " parts (no config is nested that deep)");
  }
  nlohmann::json* node = &document;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = path.find('.', start);
    const std::string key = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (key.empty()) throw InputError(where + ": empty key in the path `" + path + "`");
    if (!node->is_object()) {
      throw InputError(where + ": `" + path.substr(0, start - 1) + "` is not an object, so it has no key `" +
                       key + "`");
    }
    if (dot == std::string::npos) {
      // JSON Merge Patch (RFC 7396) of {key: value}: an object merges into the one there, key by
      // key (so `plant.masses={"platform":0.2}` keeps the config's other masses); a null removes
      // the key (its default applies); anything else replaces it.
      if (value.is_null()) {
        node->erase(key);
      } else {
        merge_patch((*node)[key], value);
      }
      return;
    }
    node = &(*node)[key];
    if (node->is_null()) *node = nlohmann::json::object();
    start = dot + 1;
  }
}

const std::vector<std::string>& identify_log_columns() {
  static const std::vector<std::string> columns{"t",        "theta1",   "theta2",   "theta3",  "dtheta1",
                                                "dtheta2",  "dtheta3",  "ddtheta1", "ddtheta2", "ddtheta3",
                                                "tau1",     "tau2",     "tau3"};
  return columns;
}

namespace {

// output.columns: "all" (empty: every column), "identify", or a list of the log's column names.
std::vector<std::string> read_log_columns(JsonReader& output, const Scenario& scenario) {
  const nlohmann::json* value = output.raw("columns");
  if (!value || !value->is_array()) {
    return output.text("columns", "all", {"all", "identify"}) == "identify" ? identify_log_columns() : std::vector<std::string>{};
  }
  const std::vector<std::string> available = log_columns(scenario);
  std::string known;
  for (const std::string& column : available) known += (known.empty() ? "" : ", ") + column;
  std::vector<std::string> columns;
  for (std::size_t i = 0; i < value->size(); ++i) {
    const nlohmann::json& item = (*value)[i];
    const std::string where = "columns[" + std::to_string(i) + "]";
    if (!item.is_string() || std::find(available.begin(), available.end(), item.get<std::string>()) == available.end()) {
      output.fail_value(where, item, "expected one of this run's log columns: " + known);
    }
    if (std::find(columns.begin(), columns.end(), item.get<std::string>()) != columns.end()) {
      output.fail_value(where, item, "a column named twice");
    }
    columns.push_back(item.get<std::string>());
  }
  return columns;
}

}  // namespace

// The plant (config.plant): its model, actuators, integrator, MuJoCo settings and hand. Returns
// the plant's model description (the controller's model defaults to it).
ModelDescription read_plant(JsonReader& root, const Geometry& geometry, double gravity, LoadedConfig& config) {
  Scenario& scenario = config.scenario;
  const std::string& source = config.source;
  JsonReader plant = root.object("plant");
  const std::string plant_type = plant.text("model", "rigid", {"rigid", "lumped", "mujoco"});
  if (plant_type == "mujoco" && !kHaveMujoco) {
    plant.fail_value("model", plant_type, "needs a build with MuJoCo, and this one has none (install libmujoco-dev "
                                          "and rebuild, or use rigid or lumped)");
  }
  // A MuJoCo plant is the rigid-body mechanism built of bodies: its reference model is the rigid one.
  ModelDescription plant_model = read_model_description(plant, plant_type, ModelDescription{});
  if (plant_type == "mujoco") plant_model.type = "rigid";
  scenario.plant.model = build_model(geometry, gravity, plant_model);
  config.plant_masses = plant_model.masses;
  config.plant_disk = plant_model.disk;
  scenario.plant.actuator = read_actuator(plant.object("actuator"));
  scenario.plant.integrator = read_integrator(plant.object("integrator"));
  const MujocoSettings mujoco = read_mujoco(plant.object("mujoco"));
  if (plant.has("transmission")) {
    JsonReader reader = plant.object("transmission");
    Transmission& t = scenario.plant.transmission.emplace();
    if (reader.has("cable") && reader.has("stiffness")) {
      reader.fail("cable", "give the stiffness or the cable it comes from, not both");
    }
    if (reader.has("cable")) {  // k = 2 EA R² / L: the loop's two strands, each EA/L, at the sector's radius
      JsonReader cable = reader.object("cable");
      const double ea = cable.required_number("EA", Range::positive());
      const double length = cable.required_number("free_length", Range::positive());
      cable.finish();
      t.stiffness.setConstant(2 * ea * geometry.disk_radius * geometry.disk_radius / length);
      t.stiffness_key = "plant.transmission.cable (EA " + format_number(ea, 6) + " N, free_length " + format_number(length, 6) + " m)";
    } else {
      t.stiffness = reader.vector3("stiffness", Eigen::Vector3d::Zero(), Range::positive(), true);
    }
    t.damping = reader.vector3("damping", Eigen::Vector3d::Zero(), Range::non_negative(), true);
    // The capstan's grip: all three keys, or none (a cable that never slips).
    const bool grip = reader.has("pretension") || reader.has("wraps") || reader.has("friction_coefficient");
    if (grip) {
      const double pretension = reader.required_number("pretension", Range::positive());
      const double wraps = reader.required_number("wraps", Range::positive());
      const double mu = reader.required_number("friction_coefficient", Range::positive());
      t.grip_torque_Nm = 2 * geometry.disk_radius * pretension * std::tanh(mu * std::numbers::pi * wraps);
    }
    reader.finish();
    if (!(t.stiffness.array() > 0).all()) reader.fail("stiffness", "missing: the cable's torsional stiffness at the joint [N*m/rad]");
    if (plant_type == "mujoco" && grip) {
      reader.fail("pretension", "the MuJoCo plant's cable does not slip (its tendon has no grip): the capstan's grip is the "
                                "rigid and lumped plants' (plant.model rigid or lumped), or leave out pretension, wraps and "
                                "friction_coefficient");
    }
    if (!(scenario.plant.actuator.rotor_inertia.array() > 0).all()) {
      throw InputError(source + ": plant.transmission: needs plant.actuator.rotor_inertia > 0 on every joint (the rotor "
                                "is the body the cable joins to the arm)");
    }
    if (plant_type != "mujoco" && scenario.plant.integrator.method != IntegratorMethod::rk4) {
      throw InputError(source + ": plant.transmission: needs plant.integrator.method rk4 (its substeps are chosen from "
                                "the cable's fastest mode)");
    }
  }
  const bool hand_given = plant.has("hand");
  if (hand_given) {
    JsonReader hand = plant.object("hand");
    Hand& h = scenario.plant.hand.emplace();
    h.mass_kg = hand.number("mass", h.mass_kg, Range::non_negative());
    h.stiffness_N_per_m = hand.number("stiffness", h.stiffness_N_per_m, Range::non_negative());
    h.damping_Ns_per_m = hand.number("damping", h.damping_Ns_per_m, Range::non_negative());
    hand.finish();
  }
  plant.finish();
  if (plant_type == "mujoco") {
    scenario.plant.mujoco = MujocoMechanism{geometry, gravity, plant_model.masses, plant_model.disk,
                                            scenario.plant.actuator, mujoco, scenario.plant.transmission};
  }
  require_positive_definite(scenario.plant.model, "plant", source);

  return plant_model;
}

// The controller's type, gains, period and model (config.controller); the wall and the torque
// file are read once the duration is known (read_controller_inputs). Returns the torque file.
std::optional<std::string> read_controller(JsonReader& controller, const Geometry& geometry, double gravity,
                                           const ModelDescription& plant_model, LoadedConfig& config) {
  Scenario& scenario = config.scenario;
  const std::string& source = config.source;
  ControllerSettings& c = scenario.controller;
  const std::string type_name = controller.text(
      "type", "computed_torque",
      {"computed_torque", "pd", "pd_gravity", "feedforward", "none", "open_loop", "virtual_wall", "impedance"});
  parse_controller_type(type_name, c.type);
  c.kp = controller.vector3("kp", c.kp, Range::non_negative(), true);
  c.kd = controller.vector3("kd", c.kd, Range::non_negative(), true);
  c.period_s = controller.number("period", c.period_s, Range{0.0, 1.0, true, false});
  {
    JsonReader model = controller.object("model");
    const std::string model_type = model.text("type", "lumped", {"lumped", "rigid"});
    ModelDescription fallback = plant_model;
    fallback.split = RodSplit{};  // the paper's 2/3 unless the controller's model says otherwise
    const ModelDescription description = read_model_description(model, model_type, fallback);
    model.finish();
    c.model = build_model(geometry, gravity, description);
    require_positive_definite(c.model, "controller.model", source);
  }
  std::optional<std::string> torque_file = controller.optional_text("torque_file");
  if (scenario.plant.mujoco) {
    const double step = scenario.plant.mujoco->settings.timestep_s;
    const double ratio = c.period_s / step;
    if (std::abs(ratio - std::round(ratio)) > 1e-6 * ratio || std::round(ratio) < 1) {
      throw InputError(source + ": plant.mujoco.timestep = " + format_number(step) +
                       " s: controller.period = " + format_number(c.period_s) + " s must be a whole number of it");
    }
  }

  return torque_file;
}

// A wall {point, normal, stiffness, damping} (controller.wall, controller.environment.walls[i]).
VirtualWall read_wall(JsonReader wall) {
  VirtualWall w;
  w.point = wall.required_vector3("point");
  const Eigen::Vector3d normal = wall.required_vector3("normal");
  if (!(normal.norm() > 1e-9)) wall.fail_value("normal", vector_json(normal), "expected a non-zero vector (the side of free space)");
  w.normal = normal.normalized();
  w.stiffness_N_per_m = wall.number("stiffness", w.stiffness_N_per_m, Range::non_negative());
  w.damping_Ns_per_m = wall.number("damping", w.damping_Ns_per_m, Range::any());
  wall.finish();
  return w;
}

// An identify report as the compensation's model (docs/haptics.md "Impedance rendering"): its
// identified lumped base parameters, on this config's mechanism, and its friction if it fitted
// one. A report is someone else's file: it is checked against the report schema first, and its
// mechanism must be this config's.
struct ReportModel {
  DynamicModel model;
  bool has_friction = false;
  ActuatorParameters friction;
};

ReportModel read_report_model(const std::filesystem::path& file, const DynamicModel& config_model) {
  const std::string source = input_name(file);
  const nlohmann::json report = read_json_file(file);
  if (!(report.is_object() && report.contains("rod_split") && report.contains("models"))) {
    const std::string kind = delta_sim_file_kind(report);
    throw InputError(source + ": is " + (kind.empty() ? std::string("a JSON document of another kind") : kind) +
                     ", not an identify report (expected an identify report, as delta-sim identify --out writes it; "
                     "controller.compensation.model takes \"lumped\", \"rigid\" or such a report's path)");
  }
  std::vector<std::string> problems = schema_problems(report, SchemaId::identify_report);
  if (!problems.empty()) {
    for (std::string& line : problems) line = source + ": " + line + " (expected an identify report)";
    throw InputProblems(std::move(problems));
  }
  const nlohmann::json& mechanism = report["mechanism"];
  const Geometry& g = config_model.geometry;
  auto differs = [](double a, double b) { return !(std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b))); };
  auto refuse = [&](const std::string& what, double reported, double here) {
    throw InputError(source + ": mechanism." + what + " = " + format_number(reported) +
                     ": the report identified another mechanism than this config's (" + format_number(here) + ")");
  };
  if (differs(mechanism["gravity"].get<double>(), config_model.gravity)) {
    refuse("gravity", mechanism["gravity"].get<double>(), config_model.gravity);
  }
  if (mechanism.contains("geometry")) {
    const nlohmann::json& r = mechanism["geometry"];
    const std::pair<const char*, double> lengths[] = {{"base_radius", g.base_radius},
                                                      {"platform_radius", g.platform_radius},
                                                      {"disk_radius", g.disk_radius},
                                                      {"rod_length", g.rod_length}};
    for (const auto& [key, here] : lengths) {
      if (differs(r[key].get<double>(), here)) refuse(std::string("geometry.") + key, r[key].get<double>(), here);
    }
    for (std::size_t i = 0; i < 3; ++i) {
      const double angle = r["arm_angles_deg"][i].get<double>() * kDegree;
      const Eigen::Vector3d radial(0, std::sin(angle), std::cos(angle));
      if ((radial - g.radial[i]).norm() > 1e-9) {
        refuse("geometry.arm_angles_deg[" + std::to_string(i) + "]", r["arm_angles_deg"][i].get<double>(),
               std::atan2(g.radial[i].y(), g.radial[i].z()) / kDegree);
      }
    }
  }
  const nlohmann::json& p = report["parameters"];
  // identify bounds every base parameter at 0 (masses, inertias, gravity moments, frictions) and
  // never writes an interval that is not finite:
  // a report that says so was edited or damaged, and a compensation built on it would push the hand.
  auto value = [&](const char* key, bool non_negative) {
    const nlohmann::json& entry = p[key];
    if (entry.contains("identifiable") && entry["identifiable"] == false) {
      throw InputError(source + ": parameters." + key + ": not identifiable from that log: the report cannot say it");
    }
    if (!entry.contains("value") || !entry["value"].is_number() || !std::isfinite(entry["value"].get<double>())) {
      throw InputError(source + ": parameters." + key + ": expected an identified value (a finite number)");
    }
    const double x = entry["value"].get<double>();
    if (non_negative && x < 0) {
      throw InputError(source + ": parameters." + key + ".value = " + shortest_text(x) + ": a mass, an inertia, a gravity moment or a friction is >= 0, "
                       "and identify never writes a negative one: an edited or damaged report");
    }
    if (entry.contains("std") && !(entry["std"].is_number() && std::isfinite(entry["std"].get<double>()) && entry["std"].get<double>() >= 0)) {
      throw InputError(source + ": parameters." + key + ".std = " + describe_json_value(entry["std"]) +
                       ": expected a finite standard error >= 0, as identify writes it");
    }
    return x;
  };
  ReportModel out;
  out.model.geometry = g;
  out.model.gravity = config_model.gravity;
  out.model.parameters.end_effector_mass = value("m_e", true);
  out.model.parameters.end_effector_mass_gravity = value("m_e_grav", true);
  out.model.parameters.arm_inertia = value("I_arm", true);
  out.model.parameters.arm_gravity_moment = value("g_arm", true);
  out.model.parameters.disk_gravity_moment = value("g_disk", true);
  out.has_friction = report.value("friction", false);
  if (out.has_friction) {
    for (int j = 0; j < 3; ++j) {
      out.friction.viscous_friction[j] = value(("b" + std::to_string(j + 1)).c_str(), true);
      out.friction.coulomb_friction[j] = value(("f_c" + std::to_string(j + 1)).c_str(), true);
    }
    if (mechanism.contains("coulomb_velocity") && mechanism["coulomb_velocity"].is_number()) {
      out.friction.coulomb_velocity = mechanism["coulomb_velocity"].get<double>();
    }
  }
  return out;
}

// The impedance controller's environment and compensation (docs/haptics.md "Impedance
// rendering"); friction compensation cancels the plant's own friction (or the report's) unless given.
void read_impedance(JsonReader& controller, const std::filesystem::path& base_directory, LoadedConfig& config) {
  ControllerSettings& c = config.scenario.controller;
  JsonReader environment = controller.object("environment");
  if (environment.has("spring")) {
    JsonReader spring = environment.object("spring");
    c.environment.has_spring = true;
    c.environment.spring.point = spring.required_vector3("point");
    c.environment.spring.stiffness = spring.vector3("stiffness", Eigen::Vector3d::Zero(), Range::non_negative(), true);
    c.environment.spring.damping = spring.vector3("damping", Eigen::Vector3d::Zero(), Range::any(), true);
    spring.finish();
  }
  for (JsonReader& wall : environment.objects("walls")) c.environment.walls.push_back(read_wall(wall));
  environment.finish();
  JsonReader compensation = controller.object("compensation");
  c.compensation.gravity = compensation.boolean("gravity", true);
  ActuatorParameters plant = config.scenario.plant.actuator;  // what friction: true cancels
  std::optional<ReportModel> report;
  if (const std::optional<std::string> name = compensation.optional_text("model")) {
    const std::filesystem::path file = resolve_file(base_directory, *name);
    try {
      report = read_report_model(file, c.model);
    } catch (const InputProblems& problems) {
      std::vector<std::string> lines = problems.problems();
      for (std::string& line : lines) line = config.source + ": controller.compensation.model: " + line;
      throw InputProblems(std::move(lines));
    } catch (const InputError& error) {
      throw InputError(config.source + ": controller.compensation.model: " + error.what());
    }
    c.compensation.model = report->model;
    config.input_files.push_back(file);
  }
  if (report) {
    const bool asked = compensation.has("friction") && compensation.raw("friction")->is_boolean() &&
                       compensation.raw("friction")->get<bool>();
    if (asked && !report->has_friction) {
      compensation.fail("friction", "true asks for the report's friction, and " + input_name(config.input_files.back()) +
                                        " fitted none (identify --friction fits it)");
    }
    if (report->has_friction) plant = report->friction;
  }
  c.compensation.friction_model = plant;
  if (const nlohmann::json* friction = compensation.raw("friction"); friction && friction->is_object()) {
    JsonReader given = compensation.object("friction");
    ActuatorParameters& f = c.compensation.friction_model;
    f.viscous_friction = given.vector3("viscous_friction", plant.viscous_friction, Range::non_negative(), true);
    f.coulomb_friction = given.vector3("coulomb_friction", plant.coulomb_friction, Range::non_negative(), true);
    f.coulomb_velocity = given.number("coulomb_velocity", plant.coulomb_velocity, Range::positive());
    given.finish();
    c.compensation.friction = true;
  } else {
    c.compensation.friction = compensation.boolean("friction", false);
  }
  c.compensation.inertia = compensation.boolean("inertia", false);
  c.compensation.force_feedback = compensation.number("force_feedback", 0.0, Range::non_negative());
  c.compensation.acceleration_cutoff_hz = compensation.number("acceleration_cutoff_hz", c.compensation.acceleration_cutoff_hz,
                                                              Range{0.0, 0.5 / c.period_s, true, false});
  compensation.finish();
}

// What the controller renders or replays: the open-loop torque file, the virtual wall, the
// impedance controller's environment.
void read_controller_inputs(JsonReader& controller, const std::optional<std::string>& torque_file,
                            const std::filesystem::path& base_directory, LoadedConfig& config) {
  Scenario& scenario = config.scenario;
  ControllerSettings& c = scenario.controller;
  if (c.type == ControllerType::open_loop) {
    if (!torque_file) controller.fail("torque_file", "missing (open_loop replays joint torques from a CSV t,tau1,tau2,tau3)");
    const std::filesystem::path file = resolve_file(base_directory, *torque_file);
    c.open_loop = read_torque_table(file, scenario.duration_s, c.period_s);
    config.input_files.push_back(file);
  } else if (torque_file) {
    controller.fail("torque_file", "only the open_loop controller replays a torque file");
  }
  if (c.type == ControllerType::virtual_wall) {
    if (!controller.has("wall")) controller.fail("wall", "missing (virtual_wall renders the wall {point, normal, stiffness, damping})");
    c.wall = read_wall(controller.object("wall"));
  } else if (controller.has("wall")) {
    controller.fail("wall", "only the virtual_wall controller renders a wall (impedance: environment.walls)");
  }
  if (controller.has("passivity")) {
    if (c.type != ControllerType::virtual_wall && c.type != ControllerType::impedance) {
      controller.fail("passivity", "only the virtual_wall and impedance controllers render a force to keep passive");
    }
    JsonReader passivity = controller.object("passivity");
    Passivity& p = c.passivity.emplace();
    p.control = passivity.boolean("control", true);
    if (passivity.has("max_damping")) p.max_damping_Ns_per_m = passivity.number("max_damping", 0.0, Range::positive());
    passivity.finish();
  }
  if (c.type == ControllerType::impedance) {
    read_impedance(controller, base_directory, config);
  } else {
    for (const char* key : {"environment", "compensation"}) {
      if (controller.has(key)) controller.fail(key, "only the impedance controller takes it");
    }
  }

}

InitialState read_initial(JsonReader initial, const Geometry& geometry) {
  InitialState state;
  if (initial.has("theta_deg") && initial.has("position")) {
    initial.fail("position", "give either initial.theta_deg or initial.position, not both");
  }
  if (initial.has("position")) {
    const Eigen::Vector3d position = initial.required_vector3("position");
    try {
      state.theta = inverse_kinematics(geometry, position);
    } catch (const KinematicError& error) {
      initial.fail("position", error.what());
    }
  } else {
    state.theta =
        initial.vector3("theta_deg", Eigen::Vector3d::Zero(), Range::closed(-180.0, 180.0)) * kDegree;
  }
  state.dtheta = initial.vector3("dtheta", Eigen::Vector3d::Zero());
  initial.finish();
  return state;
}

SensorSettings read_sensors(JsonReader sensors) {
  SensorSettings s;
  s.theta_noise_std = sensors.number("theta_noise_std", 0.0, Range::non_negative());
  s.tau_noise_std = sensors.number("tau_noise_std", 0.0, Range::non_negative());
  s.tau_noise_correlation_time_s = sensors.number("tau_noise_correlation_time", 0.0, Range::non_negative());
  s.encoder_counts_per_rev = sensors.integer("encoder_counts_per_rev", 0, Range::closed(0, 1e12));
  s.seed = static_cast<std::uint64_t>(sensors.integer("seed", 1, Range::closed(0, 9.0e18)));
  s.velocity = sensors.text("velocity", "plant", {"plant", "difference"}) == "difference"
                   ? VelocitySource::difference
                   : VelocitySource::plant;
  s.encoder_side = sensors.text("encoder_side", "joint", {"joint", "motor"}) == "motor" ? EncoderSide::motor : EncoderSide::joint;
  if (sensors.has("handle_force")) {
    JsonReader force = sensors.object("handle_force");
    HandleForceSensor& h = s.handle_force.emplace();
    h.noise_std_N = force.number("noise_std", 0.0, Range::non_negative());
    h.bandwidth_hz = force.number("bandwidth_hz", 0.0, Range::non_negative());
    force.finish();
  }
  sensors.finish();
  return s;
}

void read_output(JsonReader output, LoadedConfig& config) {
  Scenario& scenario = config.scenario;
  config.output.directory = output.optional_text("directory");
  if (config.output.directory && config.output.directory->empty()) {
    output.fail_value("directory", "", "expected a folder name, got an empty string");
  }
  scenario.decimation = output.integer("decimation", 1, Range::closed(1, 1e9));
  config.output.check_free_space = output.boolean("check_free_space", true);
  // Absent: the shortest text that reads back to the same double (up to 17 digits).
  if (output.has("precision")) config.output.precision = static_cast<int>(output.integer("precision", 17, Range::closed(1, 17)));
  config.output.gzip = output.text("format", "csv", {"csv", "csv.gz"}) == "csv.gz";
  config.output.columns = read_log_columns(output, scenario);
  output.finish();
}

ExcitationLimits read_excitation(JsonReader excitation) {
  ExcitationLimits e;
  e.max_joint_speed = excitation.number("max_joint_speed", e.max_joint_speed, Range::positive());
  e.max_torque = excitation.number("max_torque", e.max_torque, Range::positive());
  e.max_jacobian_condition = excitation.number("max_jacobian_condition", e.max_jacobian_condition, Range::closed(1, 1e6));
  e.min_theta_deg = excitation.number("min_theta_deg", e.min_theta_deg, Range::closed(-180, 180));
  e.max_theta_deg = excitation.number("max_theta_deg", e.max_theta_deg, Range::closed(-180, 180));
  e.max_regressor_condition = excitation.number("max_regressor_condition", e.max_regressor_condition, Range::closed(1, 1e6));
  if (!(e.min_theta_deg < e.max_theta_deg)) {
    excitation.fail("max_theta_deg", "must be greater than min_theta_deg (" + format_number(e.min_theta_deg) + ")");
  }
  excitation.finish();
  return e;
}

namespace {

LoadedConfig read_config_sections(const nlohmann::json& document, const std::string& source,
                                  const std::filesystem::path& base_directory, SchemaCheck schema) {
  std::vector<std::string> problems;
  if (schema == SchemaCheck::whole) problems = schema_problems(document, SchemaId::config);
  if (!problems.empty()) {
    for (std::string& line : problems) line = source + ": " + line;
    throw InputProblems(std::move(problems));
  }
  LoadedConfig config;
  config.source = source;
  JsonReader root(document, "", source, config.resolved);
  root.raw("$schema");
  root.raw("description");

  const Geometry geometry = make_geometry(read_geometry(root.object("geometry")));
  const double gravity = root.number("gravity", 9.81, Range::non_negative());
  Scenario& scenario = config.scenario;

  const ModelDescription plant_model = read_plant(root, geometry, gravity, config);
  const bool hand_given = scenario.plant.hand.has_value();

  JsonReader controller = root.object("controller");
  const std::optional<std::string> torque_file = read_controller(controller, geometry, gravity, plant_model, config);

  // Trajectory, initial state, duration.
  scenario.trajectory = read_trajectory(root.object("trajectory"), base_directory, config.input_files);
  scenario.initial = read_initial(root.object("initial"), geometry);
  scenario.duration_s = root.number("duration", 5.0, Range::positive());

  read_controller_inputs(controller, torque_file, base_directory, config);
  controller.finish();

  // The hand holds the handle and follows the trajectory.
  if (hand_given) {
    if (scenario.plant.mujoco) throw InputError(source + ": plant.hand: the MuJoCo plant has no hand; use plant.model rigid or lumped");
    scenario.plant.hand->reference = scenario.trajectory;
  }

  // Sensors, output, metrics.
  scenario.sensors = read_sensors(root.object("sensors"));
  if (scenario.sensors.handle_force && !hand_given) {
    throw InputError(source + ": sensors.handle_force: the sensor reads the hand's push on the handle, and there is no plant.hand");
  }
  if (scenario.controller.compensation.force_feedback > 0 && !scenario.sensors.handle_force) {
    throw InputError(source + ": controller.compensation.force_feedback = " + format_number(scenario.controller.compensation.force_feedback) +
                     ": needs sensors.handle_force (the sensor whose force it feeds back)");
  }
  read_output(root.object("output"), config);
  config.excitation = read_excitation(root.object("excitation"));
  {
    JsonReader metrics = root.object("metrics");
    scenario.settle_time_s = metrics.number("settle_time", 2.0, Range::non_negative());
    metrics.finish();
  }
  root.finish();
  return config;
}

}  // namespace

LoadedConfig read_config(const nlohmann::json& document, const std::string& source,
                         const std::filesystem::path& base_directory, SchemaCheck schema) {
  if (!document.is_object()) throw InputError(source + ": expected a JSON object at the top level");
  // The values as given (defaults are plausible): a unit slip is named even when it makes the
  // config fail (a rod of 243.51 "m" is a singular pose), after the failure's own line.
  std::vector<std::string> warnings = plausibility_warnings(document);
  for (std::string& warning : warnings) warning = source + ": " + warning;
  try {
    LoadedConfig config = read_config_sections(document, source, base_directory, schema);
    config.warnings = std::move(warnings);
    if (const auto cost = run_cost_warning(config.scenario)) config.warnings.push_back(source + ": " + *cost);
    return config;
  } catch (const InputError& error) {
    if (warnings.empty()) throw;
    std::vector<std::string> lines;
    if (const auto* several = dynamic_cast<const InputProblems*>(&error)) {
      lines = several->problems();
    } else {
      lines.push_back(error.what());
    }
    for (const std::string& warning : warnings) lines.push_back("warning: " + warning);
    throw InputProblems(std::move(lines));
  }
}

std::string other_delta_sim_file(const nlohmann::json& document) {
  if (!document.is_object()) return {};
  if (document.contains("rod_split") && document.contains("models")) return "an identification report (delta-sim identify --out)";
  if (document.contains("sweep_hash") && document.contains("definition")) return "a sweep's manifest (sweep-manifest.json)";
  if (document.contains("reachable_points") && document.contains("grid")) return "a workspace map's summary (workspace-summary.json)";
  if (document.contains("parameters") && document.contains("base")) return "a sweep file (delta-sim sweep SWEEP.json)";
  if (document.contains("tracking_error_m") && document.contains("config")) return "a run's summary.json";
  if (document.contains("time") && document.contains("theta") && document.contains("torque") && !document.contains("geometry")) {
    return "a recording map (delta-sim identify REC.csv --recording MAP.json)";
  }
  return {};
}

std::string delta_sim_file_kind(const nlohmann::json& document) {
  if (std::string kind = other_delta_sim_file(document); !kind.empty()) return kind;
  if (!document.is_object()) return {};
  for (const char* key : {"geometry", "plant", "controller", "trajectory", "initial", "duration"}) {
    if (document.contains(key)) return "a config (delta-sim run CONFIG)";
  }
  return {};
}

LoadedConfig load_config(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  nlohmann::json document = read_json_file(file);
  const std::string name = input_name(file);
  if (!document.is_object()) {
    throw InputError(name + ": expected a JSON object at the top level");
  }
  if (const std::string kind = other_delta_sim_file(document); !kind.empty()) {
    throw InputError(name + ": is " + kind + ", not a config (expected a config such as data/paper.json, or a run's config.json)");
  }
  for (const std::string& assignment : overrides) apply_override(document, assignment);
  return read_config(document, name, file.parent_path());
}

std::vector<std::string> config_problems(const std::filesystem::path& file,
                                         const std::vector<std::string>& overrides,
                                         const std::function<void(double)>& progress) {
  try {
    const LoadedConfig config = load_config(file, overrides);
    std::vector<std::string> problems = scenario_problems(config.scenario, TrajectoryCheck::every_tick, progress);
    for (std::string& line : problems) line = config.source + ": " + line;
    return problems;
  } catch (const InputProblems& error) {
    return error.problems();
  } catch (const InputError& error) {
    return {error.what()};
  }
}

}  // namespace delta
