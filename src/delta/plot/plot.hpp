#pragma once
// The figures `delta-sim plot` draws (docs/plotting.md), as gnuplot figures built from data:
// - a run's log: the paper's Figs. 4–8 (x tracking, y–z path, Cartesian errors, joint angles and
//   errors, joint torques), several runs overlaid on the same axes;
// - an identification report: measured vs predicted torques, residuals, the rod-split estimates;
// - a sweep's results.csv: a metric against one swept parameter (line) or two (heat map).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "delta/io/csv.hpp"
#include "delta/plot/gnuplot.hpp"

namespace delta {

/// Rows handed to gnuplot per curve at most; longer data are decimated (and the figure says so).
inline constexpr std::size_t kMaxPlotRows = 8000;

// ---- runs ---------------------------------------------------------------------------------------

/// A run's log, read once and decimated as it is read (memory bounded whatever its length), and
/// what its summary.json (beside it, if there) says about it.
struct RunLog {
  std::filesystem::path file;  // the log.csv
  std::string config_name;     // the summary's config_file, else the log's path
  std::string label;           // legend entry (set by run_figures when several runs share a name)
  double settle_time_s = 2.0;  // the summary's, else the default metrics.settle_time
  std::string status;          // the summary's status ("ok", "failed", "interrupted"), or empty
  std::string controller;      // the summary's controller type, or empty
  nlohmann::json config;       // the summary's config (the run's settings), or null
  std::size_t rows = 0;        // samples in the log
  double last_t_s = 0;         // its last time stamp
  double span_y_m = 0, span_z_m = 0;  // the widest range of y and y_d, of z and z_d
  PlotData data;               // t, X, X_d, errors [mm], theta_d and joint errors [deg], tau [N*m]
  PlotData path;               // y, z, y_d, z_d [m], paired (strided)
  std::optional<PlotData> contact;  // t, depth [mm], wall force, |hand force| [N], wall work [mJ]
};

/// The log columns the run figures need (all of them required).
const std::vector<std::string>& run_plot_columns();
/// The contact columns (a wall or a hand), drawn when the log has them (Fig. 9).
const std::vector<std::string>& contact_plot_columns();

/// Reads `log.csv` (or the folder holding it) and the summary beside it. InputError naming the
/// file and line, or the missing column.
RunLog read_run_log(const std::filesystem::path& log_or_folder);

/// Figs. 4–8 for one run, or for several overlaid (labels made unique); Fig. 9 too when a log has
/// the contact columns.
std::vector<Figure> run_figures(std::vector<RunLog> runs);

// ---- identification -----------------------------------------------------------------------------

/// Torques [N·m] of one log: measured and as predicted by each model of a report.
struct TorquePredictions {
  std::string log;                        // the log they come from
  std::vector<double> t;                  // [s]
  std::vector<std::vector<double>> tau;   // [joint][sample], measured (filtered like the fit's)
  std::vector<std::string> models;        // model names, in the report's order
  std::vector<std::vector<std::vector<double>>> predicted;  // [model][joint][sample]
};

/// Re-reads a report's log (and its validation log) as identify read it and evaluates each of
/// the report's models on it. A relative log path is tried from the working folder, then from the
/// report's folder. InputError when the report is not one identify wrote, or a log is missing.
std::vector<TorquePredictions> report_predictions(const nlohmann::json& report,
                                                  const std::filesystem::path& report_file);

/// Torques and residuals per log, and the split estimates against 2/3 and 1/2.
std::vector<Figure> identification_figures(const nlohmann::json& report, const std::string& report_name,
                                           const std::vector<TorquePredictions>& predictions);

// ---- sweeps -------------------------------------------------------------------------------------

struct SweepPlotOptions {
  std::string metric = "settled_max_m";  // a metric column of results.csv
  std::string x, y;                    // swept parameters on the axes; default the swept ones
  std::string by;                      // one curve per value of this swept parameter (with x, no y)
  bool log_x = false, log_y = false;   // logarithmic axes (the line plot's value axis is y)
  bool log_c = false;                  // a logarithmic colour scale (heat maps and scatters)
};

/// A metric against one swept parameter (a line) or two (a heat map with the values written in
/// the cells, or a coloured scatter when the points are not a grid). Runs that failed or did not
/// finish are marked and counted, not dropped. InputError for an unknown metric or parameter.
std::vector<Figure> sweep_figures(const CsvRecords& results, const SweepPlotOptions& options);

/// A workspace map (delta-sim workspace's workspace.csv): one plane of its grid (the slice it
/// holds, else the middle x) as heat maps of the force held in every direction with gravity, the
/// Jacobian's condition and the lightest and heaviest apparent mass. InputError for a missing
/// column or a cell that is neither a number nor nan.
std::vector<Figure> workspace_figures(const CsvRecords& map);

/// A transparency measurement (delta-sim transparency's transparency.csv): for each direction, the
/// felt impedance's magnitude and phase against frequency, as configured and without compensation,
/// beside the rendered environment's. InputError for a missing column or a cell that is not a number.
std::vector<Figure> transparency_figures(const CsvRecords& table);

/// A cell of a delta-sim CSV as a number; an empty cell (or `nan`, which earlier versions wrote)
/// is NaN. InputError naming file:line and the column for anything else.
double csv_number(const CsvRecords& records, std::size_t row, int column);

}  // namespace delta
