#include "delta/plot/plot_command.hpp"

#include <chrono>
#include <fstream>
#include <system_error>

#include "delta/commands/config.hpp"
#include "delta/errors.hpp"
#include "delta/io/input_files.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/commands/run.hpp"

namespace delta {

namespace fs = std::filesystem;

namespace {

const char* kind_name(PlotInputKind kind) {
  switch (kind) {
    case PlotInputKind::run_log: return "a run's log";
    case PlotInputKind::identification_report: return "an identification report";
    case PlotInputKind::sweep_results: return "a sweep's results.csv";
    case PlotInputKind::workspace_map: return "a workspace map";
    case PlotInputKind::transparency: return "a transparency measurement";
  }
  return "";
}

std::string first_line(const fs::path& file) {
  std::ifstream in = open_input_file(file);
  TextLines lines(in, file.string());
  std::string line;
  lines.next(line);
  return line;
}

// An input's data file: a folder stands for its log.csv, results.csv or workspace.csv; a run's
// summary.json for the log beside it.
fs::path data_file(const fs::path& input, PlotInputKind kind) {
  std::error_code error;
  if (fs::is_directory(input, error)) {
    if (kind == PlotInputKind::sweep_results) return input / "results.csv";
    if (kind == PlotInputKind::workspace_map) return input / "workspace.csv";
    if (kind == PlotInputKind::transparency) return input / "transparency.csv";
    return run_log_in(input);
  }
  if (kind == PlotInputKind::run_log && input.extension() == ".json") return run_log_in(input.parent_path());
  return input;
}

fs::path default_out(const PlotRequest& request) {
  if (request.out) return *request.out;
  if (request.inputs.size() > 1) {
    throw InputError("plot: " + std::to_string(request.inputs.size()) +
                     " inputs are drawn on the same axes into one set of figures: give --out DIR");
  }
  std::error_code error;
  const fs::path& input = request.inputs.front();
  if (fs::is_directory(input, error)) return input;
  const fs::path parent = input.parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

}  // namespace

PlotInputKind plot_input_kind(const fs::path& input) {
  std::error_code error;
  if (fs::is_directory(input, error)) {
    if (fs::exists(run_log_in(input), error)) return PlotInputKind::run_log;
    if (fs::exists(input / "results.csv", error)) return PlotInputKind::sweep_results;
    if (fs::exists(input / "workspace.csv", error)) return PlotInputKind::workspace_map;
    if (fs::exists(input / "transparency.csv", error)) return PlotInputKind::transparency;
    throw InputError(input.string() + ": a folder with no log.csv or log.csv.gz (a run), results.csv (a sweep), "
                     "workspace.csv (a workspace map) or transparency.csv (a transparency measurement)");
  }
  if (!fs::exists(input, error)) throw InputError(input.string() + ": no such file or folder");
  if (!fs::is_regular_file(input, error)) throw InputError(input.string() + ": not a regular file");
  if (input.extension() == ".json") {
    const nlohmann::json document = read_json_file(input);
    if (document.is_object() && document.contains("rod_split") && document.contains("models")) {
      return PlotInputKind::identification_report;
    }
    if (document.is_object() && document.contains("tracking_error_m")) return PlotInputKind::run_log;
    throw InputError(input.string() + ": expected an identification report (identify --out) or a run's summary.json");
  }
  const std::string header = first_line(input);
  if (header.rfind("run,status", 0) == 0) return PlotInputKind::sweep_results;
  if (header.rfind("x,y,z,reachable", 0) == 0) return PlotInputKind::workspace_map;
  if (header.rfind("direction_x,direction_y,direction_z,compensated", 0) == 0) return PlotInputKind::transparency;
  return PlotInputKind::run_log;
}

PlotOutcome run_plot(const PlotRequest& request) {
  const auto start = std::chrono::steady_clock::now();
  if (request.inputs.empty()) throw InputError("plot: expected an input (a log, a report or a results.csv)");
  require_gnuplot();  // before reading anything
  PlotOutcome outcome;
  outcome.kind = plot_input_kind(request.inputs.front());
  for (std::size_t i = 1; i < request.inputs.size(); ++i) {
    const fs::path& input = request.inputs[i];
    const PlotInputKind kind = plot_input_kind(input);
    if (kind != outcome.kind) {
      throw InputError(input.string() + ": is " + kind_name(kind) + ", but " + request.inputs.front().string() +
                       " is " + kind_name(outcome.kind) + "; plot draws one kind at a time");
    }
  }
  if (outcome.kind != PlotInputKind::run_log && request.inputs.size() > 1) {
    throw InputError(request.inputs[1].string() + ": plot draws " + kind_name(outcome.kind) +
                     " at a time; several inputs overlay only for run logs");
  }
  const fs::path out = default_out(request);

  std::vector<Figure> figures;
  switch (outcome.kind) {
    case PlotInputKind::run_log: {
      std::vector<RunLog> runs;
      for (const fs::path& input : request.inputs) runs.push_back(read_run_log(data_file(input, outcome.kind)));
      figures = run_figures(std::move(runs));
      break;
    }
    case PlotInputKind::identification_report: {
      const fs::path& file = request.inputs.front();
      const nlohmann::json report = read_json_file(file);
      figures = identification_figures(report, file.filename().string(), report_predictions(report, file));
      break;
    }
    case PlotInputKind::sweep_results: {
      figures = sweep_figures(read_csv_records(data_file(request.inputs.front(), outcome.kind)), request.sweep);
      break;
    }
    case PlotInputKind::workspace_map: {
      figures = workspace_figures(read_csv_records(data_file(request.inputs.front(), outcome.kind)));
      break;
    }
    case PlotInputKind::transparency: {
      figures = transparency_figures(read_csv_records(data_file(request.inputs.front(), outcome.kind)));
      break;
    }
  }
  throw_if_interrupted("plot");
  outcome.files = render_figures(figures, request.style, out);
  outcome.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return outcome;
}

std::string plot_summary_text(const PlotOutcome& outcome) {
  std::string names;
  for (const fs::path& file : outcome.files) names += (names.empty() ? "" : ", ") + file.filename().string();
  const fs::path folder = outcome.files.empty() ? fs::path() : outcome.files.front().parent_path();
  char wall[32];
  std::snprintf(wall, sizeof wall, "%.2g s", outcome.wall_time_s);
  return "delta-sim plot: " + std::to_string(outcome.files.size()) + " figure" + (outcome.files.size() == 1 ? "" : "s") +
         " of " + kind_name(outcome.kind) + " in " + folder.string() + "/ (" + wall + "): " + names + "\n";
}

}  // namespace delta
