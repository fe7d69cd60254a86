// `delta-sim transparency`: what the hand feels of an impedance-controlled device.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli.hpp"
#include "delta/commands/config.hpp"
#include "delta/design/transparency.hpp"
#include "delta/errors.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/io/escape.hpp"
#include "delta/io/json_reader.hpp"

namespace cli {

namespace {

struct TransparencyCliOptions {
  std::string config, out;
  std::vector<std::string> overrides, axes;
  std::vector<double> band;
  bool no_compare = false, quiet = false;
  delta::TransparencyRequest request;
};

// "x", "y", "z" or "X,Y,Z" (normalised).
Eigen::Vector3d parse_direction(const std::string& text) {
  if (text == "x") return Eigen::Vector3d::UnitX();
  if (text == "y") return Eigen::Vector3d::UnitY();
  if (text == "z") return Eigen::Vector3d::UnitZ();
  Eigen::Vector3d d;
  std::size_t at = 0;
  for (int i = 0; i < 3; ++i) {
    const std::size_t comma = text.find(',', at);
    if ((i < 2) != (comma != std::string::npos)) break;
    const std::string part = text.substr(at, i < 2 ? comma - at : std::string::npos);
    char* end = nullptr;
    d[i] = std::strtod(part.c_str(), &end);
    if (part.empty() || *end != '\0' || !std::isfinite(d[i])) break;
    if (i == 2) {
      if (!(d.norm() > 0)) break;
      return d.normalized();
    }
    at = comma + 1;
  }
  throw delta::InputError("transparency: --axis " + delta::visible_text(text) + ": expected x, y, z or a direction X,Y,Z (not all 0)");
}

std::string cell(double x, int digits = 4) { return std::isfinite(x) ? delta::format_number(x, digits) : std::string("-"); }

// A coordinate to the micrometre: the pose's round-off (3e-17 m) shows as 0.
std::string metres(double x) { return delta::format_number(std::round(x * 1e6) / 1e6 + 0.0, 6); }

int transparency_command(TransparencyCliOptions& cli) {
  delta::install_interrupt_handlers();
  const delta::LoadedConfig config = delta::load_config(cli.config, cli.overrides);
  print_warnings(config.warnings);
  for (const std::string& axis : cli.axes) cli.request.directions.push_back(parse_direction(axis));
  if (!cli.band.empty()) {
    cli.request.low_hz = cli.band[0];
    cli.request.high_hz = cli.band[1];
  }
  cli.request.compare = !cli.no_compare;
  const std::filesystem::path out = !cli.out.empty() ? std::filesystem::path(cli.out)
                                                     : std::filesystem::path("out") / (input_stem(cli.config) + "-transparency");
  auto last = std::chrono::steady_clock::now();
  auto progress = [&](double fraction) {
    if (cli.quiet) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last < std::chrono::seconds(1)) return;
    last = now;
    std::fprintf(stderr, "delta-sim transparency: %.0f%% of the simulated time\n", 100 * fraction);
  };
  const delta::TransparencyOutcome outcome = delta::write_transparency(config, cli.request, out, progress);
  if (!cli.quiet) {
    const nlohmann::json& s = outcome.summary;
    std::printf("delta-sim transparency: %s at (%s, %s, %s) m, %ld runs in %s s\n", delta::visible_text(config.source).c_str(),
                metres(outcome.pose[0]).c_str(), metres(outcome.pose[1]).c_str(), metres(outcome.pose[2]).c_str(), outcome.runs,
                delta::format_number(outcome.wall_time_s, 3).c_str());
    std::printf("  the hand's own mass (%s kg) is not counted; \"without\": no friction or inertia compensation\n",
                cell(config.scenario.plant.hand->mass_kg).c_str());
    std::printf("  %-10s %-22s %-22s %-13s %s\n", "axis", "felt mass [kg]", "felt friction [N]", "apparent [kg]",
                "error to 10 Hz, compensated (without)");
    for (std::size_t a = 0; a < outcome.compensated.size(); ++a) {
      const delta::AxisTransparency& c = outcome.compensated[a];
      const delta::AxisTransparency* u = a < outcome.uncompensated.size() ? &outcome.uncompensated[a] : nullptr;
      auto pair = [&](double with, double without) {
        return cell(with) + (u ? " (" + cell(without) + ")" : std::string());
      };
      std::string error = std::isfinite(c.max_error_db_to_10hz)
                              ? cell(c.max_error_db_to_10hz, 3) + " dB, " + cell(c.max_error_deg_to_10hz, 3) + " deg"
                              : std::string("- (nothing rendered)");
      if (u && std::isfinite(u->max_error_db_to_10hz)) {
        error += " (" + cell(u->max_error_db_to_10hz, 3) + " dB, " + cell(u->max_error_deg_to_10hz, 3) + " deg)";
      }
      std::printf("  %-10s %-22s %-22s %-13s %s\n", s["axes"][a].get<std::string>().c_str(),
                  pair(c.free_space.mass_kg, u ? u->free_space.mass_kg : 0).c_str(),
                  pair(c.free_space.friction_N, u ? u->free_space.friction_N : 0).c_str(),
                  cell(outcome.apparent_mass_kg[a]).c_str(), error.c_str());
      if (c.saturated || (u && u->saturated)) std::printf("  %-10s a motor reached its torque limit: the numbers are not linear\n", "");
      if (a < outcome.apparent_mass_stroke.size() && outcome.apparent_mass_stroke[a].variation() > delta::kStrokeMassVariation) {
        const delta::StrokeMass& m = outcome.apparent_mass_stroke[a];
        std::printf("  %-10s the apparent mass runs from %s to %s kg over the +-%s mm stroke (+-%s %% of its mean, %s kg): the felt mass is\n"
                    "  %-10s a fit of one constant mass to it, and the change shows as felt stiffness; a shorter --free-amplitude holds it\n",
                    "", cell(m.least_kg).c_str(), cell(m.largest_kg).c_str(), cell(1e3 * cli.request.free_space_amplitude_m, 3).c_str(),
                    cell(100 * m.variation(), 3).c_str(), cell(m.mean_kg).c_str(), "");
      }
      for (const delta::AxisTransparency* each : {&c, u}) {
        if (each && !each->free_space_note.empty()) {
          std::printf("  %-10s %s%s\n", "", each == u ? "without compensation: " : "", each->free_space_note.c_str());
        }
      }
    }
    std::printf("  wrote %s and %s\n", delta::visible_text(outcome.csv_file.string()).c_str(),
                delta::visible_text(outcome.summary_file.string()).c_str());
  }
  if (!outcome.ok()) {
    for (const auto& failure : outcome.summary["failures"]) {
      std::fprintf(stderr, "delta-sim transparency: %s\n", delta::visible_text(failure.get<std::string>()).c_str());
    }
    std::fprintf(stderr, "delta-sim transparency: %ld of %ld runs failed (their numbers are null; the rest is written)\n",
                 outcome.failed_runs, outcome.runs);
    return delta::kExitRunFailed;
  }
  return delta::kExitOk;
}

}  // namespace

Subcommand add_transparency(CLI::App& app) {
  const auto options = std::make_shared<TransparencyCliOptions>();
  TransparencyCliOptions& t = *options;
  CLI::App* sub = app.add_subcommand(
      "transparency",
      "Measure what the hand feels of an impedance-controlled device (controller.type \"impedance\", with\n"
      "plant.hand) at the config's initial pose: the felt mass and friction in free space (a fit of the hand's\n"
      "force over a slow and a fast motion), and the felt impedance Z = F/v from stepped sines beside the rendered\n"
      "spring's, as configured and without friction and inertia compensation. Writes transparency.csv and\n"
      "transparency-summary.json; `delta-sim plot` of the folder draws the Bode figure.");
  sub->add_option("CONFIG", t.config, "Config file (JSON); - reads it from standard input")->required();
  sub->add_option("--set", t.overrides, "Override a value by dotted path, as for run (repeatable)");
  sub->add_option("--axis", t.axes, "x, y, z or a direction X,Y,Z (repeatable; default x, y and z)");
  sub->add_option("--amplitude", t.request.amplitude_m, "The hand's reference amplitude in the frequency test [m]")
      ->capture_default_str()->check(kPositive);
  sub->add_option("--band", t.band, "LOW,HIGH [Hz]: the stepped sines' band (default 0.1,30)")->expected(2)->delimiter(',')->check(kPositive);
  sub->add_option("--frequencies", t.request.frequencies, "Stepped sines in the band, logarithmically spaced")
      ->capture_default_str()->check(kPositiveWhole);
  sub->add_option("--free-amplitude", t.request.free_space_amplitude_m, "The hand's reference amplitude in the free-space motions [m]")
      ->capture_default_str()->check(kPositive);
  sub->add_flag("--no-compare", t.no_compare, "Measure only as configured, not also without friction and inertia compensation");
  sub->add_option("--jobs,-j", t.request.jobs, "Threads (default: one per CPU this process may use)")->check(kPositiveWhole);
  sub->add_option("--out", t.out, "Output folder (default: out/<config name>-transparency)")
      ->check(kNotEmpty)
      ->check(folder_not_stream("transparency.csv and transparency-summary.json"));
  sub->add_flag("--quiet,-q", t.quiet, "Print nothing but errors");
  return {sub, [options] { return transparency_command(*options); }};
}

}  // namespace cli
