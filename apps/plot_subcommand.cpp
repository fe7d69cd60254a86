// `delta-sim plot`: draw figures with gnuplot.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli.hpp"
#include "delta/errors.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/plot/plot_command.hpp"

namespace cli {

namespace {

struct PlotCliOptions {
  std::vector<std::string> inputs;
  std::string out, format = "png", size, metric = "settled_max_m", x, y, log;
  bool quiet = false;
};

int plot_command(const PlotCliOptions& cli) {
  delta::PlotRequest request;
  request.inputs.assign(cli.inputs.begin(), cli.inputs.end());
  if (!cli.out.empty()) request.out = cli.out;
  request.style.format = delta::parse_image_format(cli.format);
  if (!cli.size.empty()) delta::parse_image_size(cli.size, request.style);
  request.sweep.metric = cli.metric;
  request.sweep.x = cli.x;
  request.sweep.y = cli.y;
  if (!cli.log.empty()) {
    if (cli.log != "x" && cli.log != "y" && cli.log != "xy") throw delta::InputError("--log " + cli.log + ": expected x, y or xy");
    request.sweep.log_x = cli.log.find('x') != std::string::npos;
    request.sweep.log_y = cli.log.find('y') != std::string::npos;
  }
  delta::install_interrupt_handlers();  // Ctrl-C ends gnuplot and removes the temporary folder
  const delta::PlotOutcome outcome = delta::run_plot(request);
  if (!cli.quiet) std::fputs(delta::plot_summary_text(outcome).c_str(), stdout);
  return delta::kExitOk;
}

}  // namespace

Subcommand add_plot(CLI::App& app) {
  const auto options = std::make_shared<PlotCliOptions>();
  PlotCliOptions& plot = *options;
  CLI::App* plot_app = app.add_subcommand(
      "plot",
      "Draw figures with gnuplot (Debian: gnuplot-nox). What INPUT is decides what is drawn.\n"
      "A run's log.csv, its folder or its summary.json: the paper's Figs. 4-8 (x tracking, y-z path,\n"
      "Cartesian errors, joint angles and errors, joint torques); several runs overlay on the same axes.\n"
      "An identification report (identify --out): measured vs predicted torques, residuals, and the\n"
      "rod-split estimates against 2/3 and 1/2 (and the validation log's, if it has one).\n"
      "A sweep's results.csv or its folder: --metric against one swept parameter, or a heat map of two.\n"
      "Long logs are decimated for drawing (min and max of each bucket), and the figure says so.\n"
      "See docs/plotting.md.");
  plot_app->add_option("INPUT", plot.inputs, "log.csv | run folder | summary.json | report.json | results.csv | sweep folder")
      ->required()
      ->check(file_not_stream("plot reads its input by name (what it is decides the figures, and a log is read twice)"));
  plot_app->add_option("--out", plot.out, "Folder for the images (default: the input's folder; required for several inputs)")
      ->check(kNotEmpty)
      ->check(folder_not_stream("one image per figure"));
  plot_app->add_option("--format", plot.format, "png, svg or pdf")->capture_default_str();
  plot_app->add_option("--size", plot.size, "Image size WxH in pixels (pdf: 100 px per inch), default 1000x750");
  plot_app->add_option("--metric", plot.metric,
                       "Sweeps: the results.csv column to draw (rms_m, max_m, settled_rms_m, settled_max_m, "
                       "max_abs_torque_Nm1..3, wall_time_s)")
      ->capture_default_str();
  plot_app->add_option("--x", plot.x, "Sweeps: the swept parameter on the horizontal axis (default: the first)");
  plot_app->add_option("--y", plot.y, "Sweeps: a second swept parameter, for a heat map (default: the second, if any)");
  plot_app->add_option("--log", plot.log, "Sweeps: logarithmic axes, x, y (the metric) or xy");
  plot_app->add_flag("--quiet,-q", plot.quiet, "Print nothing but errors");
  return {plot_app, [options] { return plot_command(*options); }};
}

}  // namespace cli
