#pragma once
// `delta-sim plot`: what the inputs are (run logs or their folders, an identification report, a
// sweep's results.csv or its folder) decides which figures are drawn (docs/plotting.md).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "delta/plot/gnuplot.hpp"
#include "delta/plot/plot.hpp"

namespace delta {

enum class PlotInputKind { run_log, identification_report, sweep_results, workspace_map, transparency };

struct PlotRequest {
  std::vector<std::filesystem::path> inputs;
  std::optional<std::filesystem::path> out;  // default: the folder of the (one) input
  ImageStyle style;
  SweepPlotOptions sweep;
};

struct PlotOutcome {
  PlotInputKind kind = PlotInputKind::run_log;
  std::vector<std::filesystem::path> files;  // the images written
  double wall_time_s = 0;
};

/// What an input is, from its name, its first line or its keys; InputError when it is none of them.
PlotInputKind plot_input_kind(const std::filesystem::path& input);

/// Reads the inputs, draws, and writes the images. InputError for bad input (exit 2), RunError
/// when gnuplot fails, IoError when an image cannot be written.
PlotOutcome run_plot(const PlotRequest& request);

/// "plot: 5 figures in out/paper/ (fig4-x-tracking.png, ...)".
std::string plot_summary_text(const PlotOutcome& outcome);

}  // namespace delta
