// A workspace map (workspace.csv) drawn (docs/plotting.md §4): one plane of the grid, as heat
// maps of the isotropic force (with gravity), the Jacobian's condition and the apparent mass.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>

#include "delta/errors.hpp"
#include "delta/plot/plot.hpp"

namespace delta {

namespace {

// The value in `values` below which a fraction q of them lie (q in [0, 1]); values not empty.
double quantile(std::vector<double> values, double q) {
  const auto k = static_cast<std::size_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

struct Quantity {
  const char* column;
  const char* label;
  double scale;
  bool log;  // colour on a log scale
};

constexpr Quantity kQuantities[] = {
    {"isotropic_force_with_gravity_N", "force held [N]", 1, false},
    {"jacobian_condition", "condition of {/:Italic J}", 1, true},
    {"apparent_mass_min_kg", "lightest mass [g]", 1e3, false},
    {"apparent_mass_max_kg", "heaviest mass [g]", 1e3, false},
};

}  // namespace

double csv_number(const CsvRecords& records, std::size_t row, int column) {
  const std::string& text = records.rows[row][static_cast<std::size_t>(column)];
  if (text.empty() || text == "nan") return std::nan("");
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size()) {
    throw InputError(records.source + ":" + std::to_string(records.lines[row]) + ": " + records.header[static_cast<std::size_t>(column)] +
                     " = \"" + text + "\": expected a number, or an empty cell");
  }
  return value;
}

std::vector<Figure> workspace_figures(const CsvRecords& map) {
  const char* axes[] = {"x", "y", "z"};
  int axis_column[3];
  for (int a = 0; a < 3; ++a) {
    axis_column[a] = map.find(axes[a]);
    if (axis_column[a] < 0) throw InputError(map.source + ":1: missing column " + std::string(axes[a]) + " (expected delta-sim workspace's workspace.csv)");
  }
  if (map.rows.empty()) throw InputError(map.source + ": no rows");
  // The plane: the axis the map holds constant (a --slice), else x at its middle grid value.
  std::vector<std::vector<double>> levels(3);
  for (int a = 0; a < 3; ++a) {
    for (std::size_t r = 0; r < map.rows.size(); ++r) levels[a].push_back(csv_number(map, r, axis_column[a]));
    std::sort(levels[a].begin(), levels[a].end());
    levels[a].erase(std::unique(levels[a].begin(), levels[a].end()), levels[a].end());
  }
  int normal = 0;
  for (int a = 0; a < 3; ++a) {
    if (levels[a].size() == 1) normal = a;
  }
  const double plane = levels[normal][levels[normal].size() / 2];
  const int u = normal == 0 ? 1 : 0, v = normal == 2 ? 1 : 2;  // the plane's axes, in order
  std::vector<std::size_t> rows;
  for (std::size_t r = 0; r < map.rows.size(); ++r) {
    if (csv_number(map, r, axis_column[normal]) == plane) rows.push_back(r);
  }
  const bool held = levels[normal].size() == 1;
  const std::string where = std::string(axes[normal]) + " = " + gnuplot_number(plane * 1e3, "%.4g") + " mm";
  const std::string hint = held ? "" : "the middle of the grid (workspace --slice " + std::string(axes[normal]) + "=VALUE for another plane)";
  std::string s = corner_note({hint, "white: out of reach; colours span the 2nd-98th percentile"});
  // Four panels placed by hand, each with its colour bar to its right (PT, PB: the rows' top and
  // bottom, PH a row's height, PW a column's width).
  s += "set multiplot title TITLE font BIG\nPT = " + panels_top() + "-lh(1.2); PB = lh(5.2); PH = (PT-PB-lh(4.4))/2\n";
  // The columns' width: the y label and tics on the left, each colour bar and its tics to its panel's right.
  s += "PW = (1-cw(29))/2\n";
  s += "set cbtics font NOTE\nset colorbox user size cw(1.2), PH*0.55\n";
  s += "set size ratio -1\nset tics out nomirror\nunset key\n";
  s += fitted_tics("x", levels[u].front() * 1e3, levels[u].back() * 1e3, "0.3", 4) +
       fitted_tics("y", levels[v].front() * 1e3, levels[v].back() * 1e3, "0.3");
  s += "set xlabel " + gnuplot_string("{/:Italic " + std::string(axes[u]) + "} [mm]") + "\nset ylabel " + gnuplot_string("{/:Italic " + std::string(axes[v]) + "} [mm]") + "\n";
  s += "set palette defined (0 '#440154', 0.35 '#31688e', 0.65 '#35b779', 1 '#fde725')\n";
  const double step_u = levels[u].size() > 1 ? (levels[u][1] - levels[u][0]) * 1e3 : 1;
  const double step_v = levels[v].size() > 1 ? (levels[v][1] - levels[v][0]) * 1e3 : 1;
  s += "set xrange [" + gnuplot_number(levels[u].front() * 1e3 - step_u / 2) + ":" + gnuplot_number(levels[u].back() * 1e3 + step_u / 2) + "]\n";
  s += "set yrange [" + gnuplot_number(levels[v].front() * 1e3 - step_v / 2) + ":" + gnuplot_number(levels[v].back() * 1e3 + step_v / 2) + "]\n";
  int block = 0;
  for (const Quantity& q : kQuantities) {
    const int column = map.find(q.column);
    if (column < 0) throw InputError(map.source + ":1: missing column " + std::string(q.column) + " (expected delta-sim workspace's workspace.csv)");
    std::string data = "$w" + std::to_string(block) + " << EOD\n";
    std::vector<double> finite;
    for (std::size_t r : rows) {
      const double value = csv_number(map, r, column) * q.scale;
      if (std::isfinite(value)) finite.push_back(value);
      data += gnuplot_number(csv_number(map, r, axis_column[u]) * 1e3, "%.10g") + " " +
              gnuplot_number(csv_number(map, r, axis_column[v]) * 1e3, "%.10g") + " " +
              (std::isfinite(value) ? gnuplot_number(value, "%.10g") : "NaN") + "\n";
    }
    s += data + "EOD\n";
    const std::string left = block % 2 == 0 ? "cw(11)" : "cw(20)+PW", right = block % 2 == 0 ? "cw(11)+PW" : "1-cw(9)";
    const std::string top = block < 2 ? "PT" : "PB+PH", bottom = block < 2 ? "PT-PH" : "PB";
    s += "set lmargin at screen " + left + "; set rmargin at screen " + right + "; set tmargin at screen " + top +
         "; set bmargin at screen " + bottom + "\nset colorbox user origin " + right + "+cw(0.8), " + bottom + "+PH*0.12\n";
    s += "set title " + gnuplot_string(q.label) + " font SMALL\n";
    // Axis labels on the outer panels only: the left column and the bottom row.
    // The right column shares the left's axes: no y tic labels.
    s += block % 2 == 0 ? "set ylabel " + gnuplot_string("{/:Italic " + std::string(axes[v]) + "} [mm]") + "\nset format y '%g'\n"
                        : "unset ylabel\nset format y ''\n";
    s += block >= 2 ? "set xlabel " + gnuplot_string("{/:Italic " + std::string(axes[u]) + "} [mm]") + "\n" : "unset xlabel\n";
    s += q.log ? "set logscale cb\nset cbtics (1, 1.5, 2, 3, 5, 7, 10, 20, 50, 100, 1000)\n" : "unset logscale cb\nset cbtics autofreq\n";
    if (finite.empty()) {
      s += "set cbrange [0:1]\nset label 9 'nothing reachable in this plane' at graph 0.5, graph 0.5 center front\n";
    } else {
      double low = quantile(finite, 0.02), high = quantile(finite, 0.98);
      if (!(high > low)) high = low + (low == 0 ? 1 : std::abs(low) * 0.01);
      s += "unset label 9\nset cbrange [" + gnuplot_number(low) + ":" + gnuplot_number(high) + "]\n";
      if (!q.log) s += fitted_tics("cb", low, high, "0.3");
    }
    s += "plot $w" + std::to_string(block) + " using 1:2:3 with image\n";
    ++block;
  }
  s += "unset multiplot\n";
  return {{"workspace-" + std::string(axes[normal]) + "-slice", "workspace, the plane " + where, s, 1.3}};
}

}  // namespace delta
