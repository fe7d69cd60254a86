// A sweep's results.csv drawn (docs/plotting.md §3): a metric against one swept parameter (a line)
// or two (a heat map with the values in the cells, or a coloured scatter when not a grid).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <set>

#include "delta/errors.hpp"
#include "delta/plot/plot.hpp"

namespace delta {

namespace {

// How a metric column is shown: its name on an axis and the factor from its SI value.
struct MetricDisplay {
  std::string label;
  double scale = 1;
};

// The tracking errors were `rms`, `max`, `settled_rms`, `settled_max` in results.csv files of
// earlier versions; either name finds the column.
std::string tracking_alias(const std::string& metric) {
  for (const char* name : {"rms", "max", "settled_rms", "settled_max"}) {
    if (metric == name) return metric + "_m";
    if (metric == std::string(name) + "_m") return name;
  }
  return {};
}

MetricDisplay display_of(std::string metric) {
  if (metric == "rms_m" || metric == "max_m" || metric == "settled_rms_m" || metric == "settled_max_m") metric.resize(metric.size() - 2);
  if (metric == "rms") return {"rms tracking error |X - X_d| [mm]", 1e3};
  if (metric == "max") return {"max tracking error |X - X_d| [mm]", 1e3};
  if (metric == "settled_rms") return {"settled rms tracking error [mm]", 1e3};
  if (metric == "settled_max") return {"settled max tracking error [mm]", 1e3};
  if (metric.rfind("max_abs_torque_Nm", 0) == 0) return {"max |tau" + metric.substr(17) + "| [N*m]", 1};
  if (metric == "wall_time_s") return {"wall time per run [s]", 1};
  if (metric == "energy_generated_J") return {"energy the device generated over the contact [mJ]", 1e3};
  if (metric == "peak_penetration_m") return {"deepest into the wall [mm]", 1e3};
  if (metric == "peak_wall_force_N") return {"peak wall force [N]", 1};
  if (metric == "generated_net_energy") return {"this run generated net energy (1) or not (0)", 1};
  if (metric == "passive") return {"passive by Colgate's condition (1) or not (0)", 1};
  if (metric == "stable") return {"stable (1) or kept oscillating late in the hold (0)", 1};
  if (metric == "oscillation_decay_per_s") return {"decay rate of the oscillation late in the hold [1/s]", 1};
  if (metric == "stability_limit_N_per_m") return {"stiffness limit of the linearised contact [N/m]", 1};
  if (metric == "bounces") return {"rebounds into the wall", 1};
  return {metric, 1};
}

std::optional<double> parse_number(const std::string& text) {
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

// One swept parameter's values: numbers, or (arrays, text) categories drawn at 0, 1, 2, ...
struct Axis {
  std::string name;
  bool numeric = true;
  std::vector<std::string> categories;  // distinct values in order of appearance, when not numeric
  std::vector<double> positions;        // per row

  // Distinct positions, sorted.
  std::vector<double> levels() const {
    std::set<double> distinct(positions.begin(), positions.end());
    return {distinct.begin(), distinct.end()};
  }
  std::string tics() const {
    if (numeric) return {};
    std::string s = "(";
    for (std::size_t i = 0; i < categories.size(); ++i) s += std::string(i ? ", " : "") + gnuplot_string(categories[i]) + " " + std::to_string(i);
    return s + ")";
  }
};

Axis axis_of(const CsvRecords& results, int column) {
  Axis axis;
  axis.name = results.header[static_cast<std::size_t>(column)];
  for (const auto& row : results.rows) axis.numeric = axis.numeric && parse_number(row[static_cast<std::size_t>(column)]).has_value();
  for (const auto& row : results.rows) {
    const std::string& cell = row[static_cast<std::size_t>(column)];
    if (axis.numeric) {
      axis.positions.push_back(*parse_number(cell));
      continue;
    }
    auto it = std::find(axis.categories.begin(), axis.categories.end(), cell);
    if (it == axis.categories.end()) it = axis.categories.insert(axis.categories.end(), cell);
    axis.positions.push_back(static_cast<double>(it - axis.categories.begin()));
  }
  return axis;
}

enum class Outcome { ok, failed, not_finished };

struct SweepTable {
  std::vector<std::string> parameters;  // the swept columns
  std::vector<Outcome> outcomes;
  std::vector<double> metric;           // displayed units; NaN when the run has none
  std::size_t ok = 0, failed = 0, not_finished = 0, undefined = 0;
};

SweepTable sweep_table(const CsvRecords& results, const std::string& metric, double scale) {
  if (results.header.size() < 3 || results.header[0] != "run" || results.header[1] != "status") {
    throw InputError(results.source + ":1: expected a sweep's results.csv (columns run, status, the swept parameters, the metrics)");
  }
  // The metrics start at a run's rms_m (rms in an earlier build's), or a transparency
  // measurement's first felt_mass_kg_ column.
  int first_metric = results.find("rms_m") >= 2 ? results.find("rms_m") : results.find("rms");
  for (std::size_t c = 2; first_metric < 2 && c < results.header.size(); ++c) {
    if (results.header[c].rfind("felt_mass_kg_", 0) == 0) first_metric = static_cast<int>(c);
  }
  if (first_metric < 2) throw InputError(results.source + ":1: missing column rms_m (expected a sweep's results.csv)");
  SweepTable table;
  table.parameters.assign(results.header.begin() + 2, results.header.begin() + first_metric);
  int column = results.find(metric);
  if (column < first_metric && !tracking_alias(metric).empty()) column = results.find(tracking_alias(metric));
  if (column < first_metric || metric == "error") {
    std::string known;
    for (std::size_t c = static_cast<std::size_t>(first_metric); c < results.header.size(); ++c) {
      if (results.header[c] != "error") known += (known.empty() ? "" : ", ") + results.header[c];
    }
    throw InputError("--metric " + metric + ": not a metric of " + results.source + " (expected one of " + known + ")");
  }
  for (std::size_t r = 0; r < results.rows.size(); ++r) {
    const std::string& status = results.rows[r][1];
    const std::string& cell = results.rows[r][static_cast<std::size_t>(column)];
    const std::optional<double> value = parse_number(cell);
    if (!cell.empty() && !value) {
      throw InputError(results.source + ":" + std::to_string(results.lines[r]) + ": " + results.header[static_cast<std::size_t>(column)] +
                       " = '" + cell + "': expected a number");
    }
    const Outcome outcome = status == "ok" ? Outcome::ok : status == "failed" ? Outcome::failed : Outcome::not_finished;
    table.outcomes.push_back(outcome);
    table.metric.push_back(outcome == Outcome::ok && value ? *value * scale : NAN);
    if (outcome == Outcome::ok) ++table.ok;
    if (outcome == Outcome::failed) ++table.failed;
    if (outcome == Outcome::not_finished) ++table.not_finished;
    if (outcome == Outcome::ok && !value) ++table.undefined;
  }
  if (results.rows.empty()) throw InputError(results.source + ": no runs (expected one row per run after the header)");
  return table;
}

std::string counts_note(const SweepTable& table) {
  std::string note = std::to_string(table.ok) + " ok";
  if (table.failed) note += ", " + std::to_string(table.failed) + " failed";
  if (table.not_finished) note += ", " + std::to_string(table.not_finished) + " not finished";
  if (table.undefined) note += ", " + std::to_string(table.undefined) + " ok without this metric";
  return note + " of " + std::to_string(table.outcomes.size()) + " runs";
}

// Rows "position metric" of the runs with the given outcome (ok: those with a value).
std::string points_block(const std::string& name, const Axis& x, const SweepTable& table, Outcome outcome,
                         const Axis* y = nullptr) {
  std::vector<std::size_t> rows;
  for (std::size_t r = 0; r < table.outcomes.size(); ++r) {
    if (table.outcomes[r] == outcome && (outcome != Outcome::ok || !std::isnan(table.metric[r]))) rows.push_back(r);
  }
  std::stable_sort(rows.begin(), rows.end(), [&](std::size_t a, std::size_t b) { return x.positions[a] < x.positions[b]; });
  std::string s = "$" + name + " << EOD\n";
  for (std::size_t r : rows) {
    s += gnuplot_number(x.positions[r], "%.10g") + " " + (y ? gnuplot_number(y->positions[r], "%.10g") + " " : "") +
         (std::isnan(table.metric[r]) ? "0" : gnuplot_number(table.metric[r], "%.10g")) + "\n";
  }
  return s + "EOD\n";
}

bool has_rows(const SweepTable& table, Outcome outcome) {
  return std::count(table.outcomes.begin(), table.outcomes.end(), outcome) > 0;
}

std::string marks(const SweepTable& table, bool two_d) {
  std::string s;
  const std::string at = two_d ? "1:2" : "1:(0.03)";  // a line plot marks them along its bottom
  if (has_rows(table, Outcome::failed)) {
    s += ", \\\n  $failed using " + at + " title " + gnuplot_string("failed (" + std::to_string(table.failed) + ")") +
         (two_d ? "" : " axes x1y2") + " with points pointtype 2 pointsize 2 linewidth 2 linecolor rgb '#cc0000'";
  }
  if (has_rows(table, Outcome::not_finished)) {
    s += ", \\\n  $unfinished using " + at + " title " + gnuplot_string("not finished (" + std::to_string(table.not_finished) + ")") +
         (two_d ? "" : " axes x1y2") + " with points pointtype 6 pointsize 2 linewidth 2 linecolor rgb '#777777'";
  }
  return s;
}

// Tics at 1, 2 and 5 times the powers of ten from `low` to `high` (> 0): a logarithmic axis
// spanning less than a decade still gets labels.
std::string log_tics(const char* which, const std::vector<double>& values) {
  double low = INFINITY, high = -INFINITY;
  for (double v : values) {
    if (std::isfinite(v) && v > 0) low = std::min(low, v), high = std::max(high, v);
  }
  if (!(low <= high)) return {};
  std::string tics;
  for (int decade = static_cast<int>(std::floor(std::log10(low))) - 1; decade <= static_cast<int>(std::ceil(std::log10(high))); ++decade) {
    for (double mantissa : {1.0, 2.0, 5.0}) {
      if (mantissa > 1 && high > 1000 * low) continue;  // many decades: the powers of ten are enough
      const double tic = mantissa * std::pow(10.0, decade);
      tics += (tics.empty() ? "" : ", ") + gnuplot_number(tic, "%g");
    }
  }
  return std::string("set logscale ") + which + "\nset " + which + "tics (" + tics + ")\nset m" + which + "tics 10\n";
}

std::string axis_settings(const Axis& axis, const char* which, bool logarithmic) {
  std::string s = std::string("set ") + which + "label " + gnuplot_string(axis.name) + "\n";
  if (!axis.numeric) {
    s += std::string("set ") + which + "tics " + axis.tics() + "\n";
    s += std::string("set ") + which + "range [-0.5:" + gnuplot_number(static_cast<double>(axis.categories.size()) - 0.5) + "]\n";
  } else if (logarithmic) {
    s += log_tics(which, axis.positions);
  }
  return s;
}

Figure line_figure(const SweepTable& table, const Axis& x, const SweepPlotOptions& options,
                   const MetricDisplay& display, const std::string& title) {
  const bool repeated = x.levels().size() < table.outcomes.size();  // other parameters vary too
  std::string s = points_block("ok", x, table, Outcome::ok) + points_block("failed", x, table, Outcome::failed) +
                  points_block("unfinished", x, table, Outcome::not_finished);
  s += corner_note({counts_note(table), repeated ? "other swept parameters vary: points, not a line" : ""});
  s += "set title " + gnuplot_string(title + ": " + display.label + " against " + x.name) + "\n";
  s += axis_settings(x, "x", options.log_x && x.numeric);
  s += "set ylabel " + gnuplot_string(display.label) + "\nset grid\nset key top right box opaque\n";
  if (options.log_y) s += log_tics("y", table.metric);
  s += "set y2range [0:1]\nunset y2tics\nset autoscale fix\nset offsets graph 0.04, graph 0.04, graph 0.1, graph 0.1\n";
  s += "plot $ok using 1:2 title 'ok' with " + std::string(repeated ? "points" : "linespoints") +
       " pointtype 7 pointsize 1.2 linewidth 2 linecolor rgb '#0072b2'";
  s += marks(table, false);
  return {"sweep-" + options.metric, s + "\n"};
}

Figure heat_map(const SweepTable& table, const Axis& x, const Axis& y, const SweepPlotOptions& options,
                const MetricDisplay& display, const std::string& title) {
  const std::vector<double> xs = x.levels(), ys = y.levels();
  auto index = [](const std::vector<double>& levels, double v) {
    return static_cast<double>(std::lower_bound(levels.begin(), levels.end(), v) - levels.begin());
  };
  // Cells by index (so uneven or logarithmic steps still make square cells), labelled with the value.
  std::string cells = "$cells << EOD\n", labels = "$labels << EOD\n";
  for (std::size_t r = 0; r < table.outcomes.size(); ++r) {
    const std::string at = gnuplot_number(index(xs, x.positions[r])) + " " + gnuplot_number(index(ys, y.positions[r]));
    const double v = table.metric[r];
    cells += at + " " + (std::isnan(v) ? "NaN" : gnuplot_number(v, "%.10g")) + "\n";
    const std::string text = table.outcomes[r] == Outcome::failed ? "failed"
                             : table.outcomes[r] == Outcome::not_finished ? "not run"
                             : std::isnan(v) ? "n/a" : gnuplot_number(v, "%.3g");
    labels += at + " \"" + text + "\"\n";  // a quoted field of a data block is one column
  }
  std::string s = cells + "EOD\n" + labels + "EOD\n";
  s += corner_note({counts_note(table), options.log_x || options.log_y ? "--log does not apply to a heat map" : ""});
  s += "set title " + gnuplot_string(title + ": " + display.label) + "\n";
  auto tics = [&](const Axis& axis, const std::vector<double>& levels) {
    std::string t = "(";
    for (std::size_t i = 0; i < levels.size(); ++i) {
      const std::string name = axis.numeric ? gnuplot_number(levels[i], "%.4g") : axis.categories[static_cast<std::size_t>(levels[i])];
      t += std::string(i ? ", " : "") + gnuplot_string(name) + " " + std::to_string(i);
    }
    return t + ")";
  };
  s += "set xlabel " + gnuplot_string(x.name) + "\nset ylabel " + gnuplot_string(y.name) + "\n";
  s += "set xtics " + tics(x, xs) + "\nset ytics " + tics(y, ys) + "\n";
  s += "set xrange [-0.5:" + gnuplot_number(static_cast<double>(xs.size()) - 0.5) + "]\n";
  s += "set yrange [-0.5:" + gnuplot_number(static_cast<double>(ys.size()) - 0.5) + "]\n";
  s += "set cblabel " + gnuplot_string(display.label) + "\nset palette defined (0 '#fff7ec', 0.5 '#fdbb84', 1 '#e34a33')\n";
  s += "set tics out nomirror\nunset key\n";
  s += "plot $cells using 1:2:3 with image, \\\n  $labels using 1:2:3 with labels font ',10' textcolor rgb '#000000'\n";
  return {"sweep-" + options.metric, s};
}

Figure scatter(const SweepTable& table, const Axis& x, const Axis& y, const SweepPlotOptions& options,
               const MetricDisplay& display, const std::string& title) {
  std::string s = points_block("ok", x, table, Outcome::ok, &y) + points_block("failed", x, table, Outcome::failed, &y) +
                  points_block("unfinished", x, table, Outcome::not_finished, &y);
  s += corner_note({counts_note(table), "not a grid: each run a point, coloured by its value"});
  s += "set title " + gnuplot_string(title + ": " + display.label) + "\n";
  s += axis_settings(x, "x", options.log_x && x.numeric) + axis_settings(y, "y", options.log_y && y.numeric);
  s += "set cblabel " + gnuplot_string(display.label) + "\nset palette defined (0 '#fdd49e', 0.5 '#fc8d59', 1 '#7f0000')\n";
  s += "set grid\nset offsets graph 0.03, graph 0.03, graph 0.03, graph 0.03\n";
  s += table.failed || table.not_finished ? "set key top left box opaque\n" : "unset key\n";
  s += "plot $ok using 1:2:3 title 'ok' with points pointtype 7 pointsize 1.3 palette";
  s += marks(table, true);
  return {"sweep-" + options.metric, s + "\n"};
}

// True when every (x, y) pair occurs exactly once and all combinations are there.
bool is_grid(const Axis& x, const Axis& y) {
  std::set<std::pair<double, double>> pairs;
  for (std::size_t r = 0; r < x.positions.size(); ++r) {
    if (!pairs.insert({x.positions[r], y.positions[r]}).second) return false;
  }
  return pairs.size() == x.levels().size() * y.levels().size();
}

}  // namespace

std::vector<Figure> sweep_figures(const CsvRecords& results, const SweepPlotOptions& options) {
  const MetricDisplay display = display_of(options.metric);
  const SweepTable table = sweep_table(results, options.metric, display.scale);
  auto column_of = [&](const std::string& name, const char* option) {
    const auto it = std::find(table.parameters.begin(), table.parameters.end(), name);
    if (it == table.parameters.end()) {
      std::string swept;
      for (const std::string& p : table.parameters) swept += (swept.empty() ? "" : ", ") + p;
      throw InputError(std::string(option) + " " + name + ": not a swept parameter of " + results.source +
                       " (swept: " + (swept.empty() ? "none" : swept) + ")");
    }
    return static_cast<int>(it - table.parameters.begin()) + 2;
  };
  if (table.parameters.empty()) throw InputError(results.source + ": no swept parameter columns to plot against");
  if (options.x.empty() && table.parameters.size() > 2) {
    std::string swept;
    for (const std::string& p : table.parameters) swept += (swept.empty() ? "" : ", ") + p;
    throw InputError(results.source + ": " + std::to_string(table.parameters.size()) + " swept parameters (" + swept +
                     "): choose the axes with --x PARAMETER [--y PARAMETER]");
  }
  const std::string x_name = options.x.empty() ? table.parameters[0] : options.x;
  std::string y_name = options.y;
  if (options.x.empty() && y_name.empty() && table.parameters.size() == 2) y_name = table.parameters[1];
  const Axis x = axis_of(results, column_of(x_name, "--x"));
  const std::string title = std::filesystem::path(results.source).parent_path().filename().string() + "/results.csv";
  if (y_name.empty()) return {line_figure(table, x, options, display, title)};
  const Axis y = axis_of(results, column_of(y_name, "--y"));
  if (y_name == x_name) throw InputError("--y " + y_name + ": is also --x; choose two different parameters");
  return {is_grid(x, y) ? heat_map(table, x, y, options, display, title) : scatter(table, x, y, options, display, title)};
}

}  // namespace delta
