// `delta-sim plot`: draw figures with gnuplot.
#include <cstdio>
#include <memory>
#include <optional>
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
  std::string out, format = "png", size, font, title, metric = "settled_max_m", x, y, by, log;
  std::optional<int> dpi;  // given or not: 0 is refused as every value outside 50..2400 is
  bool quiet = false, no_title = false, keep_script = false;
};

int plot_command(const PlotCliOptions& cli) {
  delta::PlotRequest request;
  request.inputs.assign(cli.inputs.begin(), cli.inputs.end());
  if (!cli.out.empty()) request.out = cli.out;
  request.style.format = delta::parse_image_format(cli.format);
  if (!cli.size.empty()) delta::parse_image_size(cli.size, request.style);
  if (!cli.font.empty()) delta::parse_image_font(cli.font, request.style);
  if (cli.dpi) delta::parse_image_dpi(*cli.dpi, request.style);
  if (!cli.title.empty() && cli.no_title) throw delta::InputError("--title and --no-title: give one of them");
  if (!cli.title.empty()) request.style.title = delta::TitleMode::custom, request.style.title_text = cli.title;
  if (cli.no_title) request.style.title = delta::TitleMode::none;
  request.style.keep_script = cli.keep_script;
  request.sweep.metric = cli.metric;
  request.sweep.x = cli.x;
  request.sweep.y = cli.y;
  request.sweep.by = cli.by;
  if (!cli.log.empty()) {
    if (cli.log.find_first_not_of("xyc") != std::string::npos) {
      throw delta::InputError("--log " + cli.log + ": expected x, y and c (the colour scale) in any combination, e.g. xy or c");
    }
    request.sweep.log_x = cli.log.find('x') != std::string::npos;
    request.sweep.log_y = cli.log.find('y') != std::string::npos;
    request.sweep.log_c = cli.log.find('c') != std::string::npos;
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
  plot_app->add_option("--format", plot.format, "png, svg, pdf or eps")->capture_default_str();
  plot_app->add_option("--size", plot.size,
                       "Image size: WxH in pixels (default 1000x750), or in inches or cm for a paper: 3.5in (a column; "
                       "each figure keeps its shape), 3.5in,2.6in, 7in, 17.8cmx8cm");
  plot_app->add_option("--font", plot.font,
                       "FACE[,PT] or ,PT: the font family and size in points (default Sans, 10 pt; 9 pt at a size in in/cm). "
                       "'Latin Modern Roman' matches LaTeX's default");
  plot_app->add_option("--dpi", plot.dpi, "PNG at a size in in/cm: dots per inch (default 300)");
  plot_app->add_option("--title", plot.title, "Every figure's title (gnuplot enhanced text: K_p, x^2); default: what it shows");
  plot_app->add_flag("--no-title", plot.no_title, "No titles (a paper puts them in the caption)");
  plot_app->add_flag("--keep-script", plot.keep_script,
                     "Write NAME.gp and NAME.dat beside each image: `gnuplot NAME.gp` in that folder redraws it");
  plot_app->add_option("--metric", plot.metric,
                       "Sweeps: the results.csv column to draw (rms_m, max_m, settled_rms_m, settled_max_m, "
                       "max_abs_torque_Nm1..3, wall_time_s)")
      ->capture_default_str();
  plot_app->add_option("--x", plot.x, "Sweeps: the swept parameter on the horizontal axis (default: the first)");
  plot_app->add_option("--y", plot.y, "Sweeps: a second swept parameter, for a heat map (default: the second, if any)");
  plot_app->add_option("--by", plot.by, "Sweeps: one curve per value of this swept parameter, against --x (at most 12)");
  plot_app->add_option("--log", plot.log,
                       "Sweeps: logarithmic scales, any of x, y (the metric on a line plot, the second parameter on a "
                       "heat map) and c (a heat map's colours), e.g. xy or c");
  plot_app->add_flag("--quiet,-q", plot.quiet, "Print nothing but errors");
  return {plot_app, [options] { return plot_command(*options); }};
}

}  // namespace cli
