// The paper's Figs. 4–8 from run logs (docs/plotting.md §1).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <stdexcept>
#include <system_error>

#include "delta/commands/config.hpp"
#include "delta/errors.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/plot/plot.hpp"
#include "delta/commands/run.hpp"

namespace delta {

namespace fs = std::filesystem;

namespace {

constexpr double kDegrees = 180.0 / M_PI;
constexpr double kMillimetres = 1e3;

// Columns of a run's data block, 1-based as gnuplot counts them.
enum Column : int {
  kT = 1, kX, kY, kZ, kXd, kYd, kZd,
  kErrorX, kErrorY, kErrorZ, kErrorNorm,      // X_d − X [mm], |X_d − X| [mm]
  kThetaD1, kThetaD2, kThetaD3,               // θ_d [deg]
  kJointError1, kJointError2, kJointError3,   // θ_d − θ [deg]
  kTau1, kTau2, kTau3,                        // [N·m]
  kColumnCount = kTau3
};

// One log row (in run_plot_columns() order) as the run block's row.
enum LogColumn : int { kLogT, kLogTheta1, kLogTau1 = 4, kLogThetaD1 = 7, kLogX = 10, kLogXd = 13 };

void run_row(const double* log, double* row) {
  row[kT - 1] = log[kLogT];
  double squared = 0;
  for (int k = 0; k < 3; ++k) {
    row[kX - 1 + k] = log[kLogX + k];
    row[kXd - 1 + k] = log[kLogXd + k];
    const double e = log[kLogXd + k] - log[kLogX + k];
    row[kErrorX - 1 + k] = kMillimetres * e;
    squared += e * e;
  }
  row[kErrorNorm - 1] = kMillimetres * std::sqrt(squared);
  for (int i = 0; i < 3; ++i) {
    row[kThetaD1 - 1 + i] = kDegrees * log[kLogThetaD1 + i];
    row[kJointError1 - 1 + i] = kDegrees * (log[kLogThetaD1 + i] - log[kLogTheta1 + i]);
    row[kTau1 - 1 + i] = log[kLogTau1 + i];
  }
}

// Data blocks $run<i> (every column against t, envelope-decimated) and $path<i> (y, z, y_d, z_d,
// paired), and the corner note when decimated.
std::string run_blocks(const std::vector<RunLog>& runs, std::string& note) {
  std::string script;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    append_data_block(script, "run" + std::to_string(i), runs[i].data);
    append_data_block(script, "path" + std::to_string(i), runs[i].path);
    if (note.empty()) note = decimation_note(runs[i].data);
  }
  return script;
}

// A channel spanning less than this, in the units it is drawn in (mm, deg, N*m, N, mJ), does not
// move: it is drawn on ± this span (fitted_axis), not on its round-off.
constexpr double kStillSpan = 1e-3;

// The smallest and largest finite value of a run-block column over the runs (times `scale`).
// From time `from_t` on, when given.
std::pair<double, double> range_of(const std::vector<RunLog>& runs, const std::vector<int>& columns, double scale = 1,
                                   double from_t = -INFINITY) {
  double low = INFINITY, high = -INFINITY;
  for (const RunLog& run : runs) {
    const std::vector<double>& t = run.data.columns[0];
    for (const int column : columns) {
      const std::vector<double>& values = run.data.columns[static_cast<std::size_t>(column - 1)];
      for (std::size_t k = 0; k < values.size(); ++k) {
        if (std::isfinite(values[k]) && t[k] >= from_t) low = std::min(low, values[k] * scale), high = std::max(high, values[k] * scale);
      }
    }
  }
  return {low, high};
}

// Time tics that fit the width (labels of up to 4 characters), over the longest run.
std::string time_tics(const std::vector<RunLog>& runs, const std::string& width = "0.8") {
  double last = 0;
  for (const RunLog& run : runs) last = std::max(last, run.last_t_s);
  return fitted_tics("x", 0, last, width, 4);
}

std::string value_tics(const std::vector<RunLog>& runs, const std::vector<int>& columns, const std::string& height,
                       double scale = 1, double from_t = -INFINITY) {
  const auto [low, high] = range_of(runs, columns, scale, from_t);
  return fitted_axis("y", low, high, height, kStillSpan);
}

// True when some run goes past the (first run's) settle time: there is a settled window to show.
bool has_settled_window(const std::vector<RunLog>& runs) {
  return std::any_of(runs.begin(), runs.end(), [&](const RunLog& run) {
    return run.last_t_s > runs.front().settle_time_s;
  });
}

// The grey band over t >= settle time, and its label (nothing when no run gets there).
std::string settled_band(const std::vector<RunLog>& runs, bool labelled = true) {
  if (!has_settled_window(runs)) return {};
  const std::string t = gnuplot_number(runs.front().settle_time_s);
  const std::string band = "set object 1 rect from first " + t + ", graph 0 to graph 1, graph 1 behind fillcolor rgb '#ececec' "
                           "fillstyle solid 1.0 noborder\n";
  double last = 0;
  for (const RunLog& run : runs) last = std::max(last, run.last_t_s);
  // The label only where the band is wide enough to hold it.
  if (!labelled || last - runs.front().settle_time_s < 0.35 * last) return band + "unset label 1\n";
  return band + "set label 1 " + gnuplot_string("settled, {/:Italic t} ≥ " + t + " s") + " at first " + t +
         ", graph 1 offset 0.5,-0.8 font NOTE textcolor rgb '#555555'\n";
}

// A panel placed by its edges, gnuplot expressions of screen fractions (for layouts `layout` cannot make).
std::string panel(const std::string& left, const std::string& right, const std::string& bottom, const std::string& top) {
  return "set lmargin at screen " + left + "; set rmargin at screen " + right + "; set bmargin at screen " + bottom +
         "; set tmargin at screen " + top + "\n";
}

// The panel of the settled window alone (t >= settle time, its own y range) drawing `curves`, or,
// when no run gets there, the panel saying so. Leaves the x range and the title as they were.
std::string settled_panel(const std::vector<RunLog>& runs, const std::string& curves, bool titled,
                          const std::vector<int>& columns) {
  const std::string t = gnuplot_number(runs.front().settle_time_s);
  std::string s = "unset object 1; unset label 1\nset ylabel ''\nunset key\n";
  s += titled ? "set title " + gnuplot_string("settled, {/:Italic t} ≥ " + t + " s") + "\n" : "unset title\n";
  if (has_settled_window(runs)) {
    double last = 0;
    for (const RunLog& run : runs) last = std::max(last, run.last_t_s);
    return s + "set xrange [" + t + ":*]\n" + fitted_tics("x", runs.front().settle_time_s, last, "0.35", 4) +
           value_tics(runs, columns, "PH", 1, runs.front().settle_time_s) + "plot " +
           curves + "\nset xrange [*:*]\nunset title\n";
  }
  s += "set label 2 " + gnuplot_string("no settled window: the run ends before " + t + " s") + " at graph 0.5, graph 0.5 center font SMALL\n";
  return s + "set xrange [0:1]\nset yrange [0:1]\nunset xtics\nunset ytics\nplot -1 notitle\n"
             "unset label 2\nset xrange [*:*]\nset yrange [*:*]\nset xtics\nset ytics\nunset title\n";
}

std::string line(std::size_t run, const std::string& dash = "1") {
  return " with lines linewidth 1.5 dashtype " + dash + " linecolor rgb " + series_colour(run);
}

const char* kDesiredStyle = " with lines linewidth 1.5 dashtype 2 linecolor rgb '#000000'";

std::string using_column(int column) { return " using 1:" + std::to_string(column); }

// " (failed)" for a run that did not end ok, as its summary says; nothing otherwise.
std::string status_suffix(const RunLog& run) { return run.status.empty() || run.status == "ok" ? "" : " (" + run.status + ")"; }

// One curve per run of a column (the legend naming the runs only when there are several).
std::string curves(const std::vector<RunLog>& runs, int column) {
  std::string s;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    s += std::string(i ? ", " : "") + "$run" + std::to_string(i) + using_column(column) + " title " +
         plain_text(runs[i].label) + line(i);
  }
  return s;
}

// Several runs: their names in their colours, in rows under the title (`top` the first row's
// centre), so no key box covers a panel; one run: nothing.
// Names per row of the runs' key: two when they are short enough to sit side by side in a column.
std::size_t runs_per_row(const std::vector<RunLog>& runs) {
  const bool short_names = std::all_of(runs.begin(), runs.end(), [](const RunLog& run) { return run.label.size() <= 18; });
  return short_names ? 2 : 1;
}

std::string runs_key(const std::vector<RunLog>& runs, const std::string& top) {
  if (runs.size() < 2) return {};
  std::vector<std::pair<std::string, std::string>> entries;
  for (std::size_t i = 0; i < runs.size(); ++i) entries.push_back({plain_text(runs[i].label + status_suffix(runs[i])), series_colour(i)});
  return text_key(entries, top, runs_per_row(runs));
}

// The lines the runs' key takes under the title (0 for one run).
double runs_key_lines(const std::vector<RunLog>& runs) {
  return runs.size() < 2 ? 0.0 : 1.1 * text_key_rows(runs.size(), runs_per_row(runs)) + 0.2;
}

const char* kRunsKeyTop = "1-lh(TL*2+0.7)";

// A single plot under the runs' key: its top edge below the key (nothing for one run).
std::string below_runs_key(const std::vector<RunLog>& runs) {
  if (runs.size() < 2) return {};
  // The title goes to the top of the image (a single plot's title sits on the plot), the key under it.
  return "unset title\nset label 998 TITLE at screen 0.5, screen 1-lh(TL*1.1) center font BIG\nset tmargin at screen " + panels_top() +
         "-lh(" + gnuplot_number(runs_key_lines(runs)) + ")\n" + runs_key(runs, kRunsKeyTop);
}

// A curve's key entry: its name for one run; none for several (their colours are named above).
std::string curve_title(const std::vector<RunLog>& runs, const std::string& name) {
  return runs.size() > 1 ? " notitle" : " title " + gnuplot_string(name + status_suffix(runs.front()));
}

// Fig. 4: x against time, desired and actual [mm].
Figure x_tracking(const std::vector<RunLog>& runs, const std::string& blocks) {
  std::string s = blocks + settled_band(runs);
  s += "set title TITLE font BIG\n";
  s += "set xlabel 'time {/:Italic t} [s]'\nset ylabel '{/:Italic x} [mm]'\nset grid\nset autoscale xfix\nset key bottom right box opaque font SMALL samplen 2\n";
  s += time_tics(runs) + value_tics(runs, {kX, kXd}, "0.7", kMillimetres) + below_runs_key(runs);
  s += "plot $run0 using 1:($" + std::to_string(kXd) + "*1e3) title 'desired {/:Italic x}_d'" + kDesiredStyle;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    s += ", \\\n  $run" + std::to_string(i) + " using 1:($" + std::to_string(kX) + "*1e3)" + curve_title(runs, "actual {/:Italic x}") + line(i);
  }
  return {"fig4-x-tracking", "{/:Italic x} tracking (Fig. 4)", s + "\n", 0.62 + 0.06 * runs_key_lines(runs)};
}

// Fig. 5: the path in the y–z plane (y horizontal, z up) [mm], desired and actual, starts marked.
Figure yz_path(const std::vector<RunLog>& runs, const std::string& blocks) {
  std::string s = blocks;
  s += "set title TITLE font BIG\n";
  // Equal scales, unless the path is (nearly) a line along one axis: gnuplot cannot draw that.
  double span_y = 0, span_z = 0;  // the widest range over the runs [m]
  for (const RunLog& run : runs) {
    span_y = std::max(span_y, run.span_y_m);
    span_z = std::max(span_z, run.span_z_m);
  }
  const bool flat = std::min(span_y, span_z) < 0.02 * std::max(span_y, span_z);
  s += std::string("set xlabel '{/:Italic y} [mm]'\nset ylabel '{/:Italic z} [mm]'\nset grid\n") + (flat ? "" : "set size ratio -1\n") +
       "set key below center horizontal nobox font SMALL samplen 2\n";
  s += fitted_tics("x", 0, 1e3 * span_y, "0.55", 4) + fitted_tics("y", 0, 1e3 * span_z, "0.7");
  s += "set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05\n" + below_runs_key(runs);
  s += "plot $path0 using ($3*1e3):($4*1e3) title 'desired' " + std::string(kDesiredStyle);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string block = "$path" + std::to_string(i);
    s += ", \\\n  " + block + " using ($1*1e3):($2*1e3)" + curve_title(runs, "actual") + line(i);
    s += ", \\\n  " + block + " every ::0::0 using ($1*1e3):($2*1e3)" + curve_title(runs, "start") +
         " with points pointtype 7 pointsize 1.2 linecolor rgb " + series_colour(i);
  }
  if (runs.size() > 1) s += ", \\\n  NaN title 'start' with points pointtype 7 pointsize 1.2 linecolor rgb '#000000'";
  return {"fig5-yz-path", "{/:Italic y}–{/:Italic z} path (Fig. 5)", s + "\n", 0.75 + 0.06 * runs_key_lines(runs)};
}

// Fig. 6: Cartesian errors X_d − X per axis [mm], and |X_d − X| on a log scale with the 3 mm mark.
Figure cartesian_errors(const std::vector<RunLog>& runs, const std::string& blocks) {
  std::string s = blocks + settled_band(runs);
  s += stacked_panels(4, 10, runs_key_lines(runs)) + runs_key(runs, kRunsKeyTop);
  const std::string height = "(" + panels_top() + "-lh(4.4))/4";
  s += "set grid\nset autoscale xfix\nunset key\nset format x ''\n" + time_tics(runs);
  const char* axes[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    s += "set ylabel " + gnuplot_string("{/:Italic e}_" + std::string(axes[k])) + "\n";
    s += value_tics(runs, {kErrorX + k}, height) + "plot " + curves(runs, kErrorX + k) + "\n";
    if (k == 0) s += "unset label 1\n";
  }
  s += "set format x '%g'\nset xlabel 'time {/:Italic t} [s]'\nset logscale y\nset ytics autofreq\nset format y '10^{%T}'\n";
  s += "set ylabel '|{/:Italic e}|'\nset label 3 '3 mm bound' at graph 0.99, first 3 right offset 0,0.6 font NOTE textcolor rgb '#444444'\nplot ";
  const std::string norm = std::to_string(kErrorNorm);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    // A zero error has no logarithm: drawn at 1 nm instead of leaving a gap.
    s += std::string(i ? ", " : "") + "$run" + std::to_string(i) + " using 1:($" + norm + " > 1e-6 ? $" + norm +
         " : 1e-6) notitle" + line(i);
  }
  s += ", 3 notitle with lines dashtype 3 linewidth 1.5 linecolor rgb '#444444'\n";
  return {"fig6-cartesian-errors", "errors {/:Italic e} = {/:Bold X}_d − {/:Bold X} [mm] (Fig. 6)", s, 1.15};
}

// The rows of a figure's panels as gnuplot variables: PT the top of the first row (under the
// title and a line for the row titles), PB the bottom of the last, PG the gap, PH a row's height.
std::string panel_rows(int rows, double gap_lines) {
  return "PT = " + panels_top() + "-lh(1.8); PB = lh(4.4); PG = lh(" + gnuplot_number(gap_lines) + "); PH = (PT-PB-" +
         std::to_string(rows - 1) + "*PG)/" + std::to_string(rows) + "\n";
}

std::string row_top(int row) { return "PT-" + std::to_string(row) + "*(PH+PG)"; }
std::string row_bottom(int row) { return row_top(row) + "-PH"; }

// Fig. 7: desired joint angles; the joint errors θ_d − θ over the whole run and in the settled window.
Figure joint_angles(const std::vector<RunLog>& runs, const std::string& blocks) {
  std::string s = blocks + settled_band(runs, false);
  s += "set multiplot title TITLE font BIG\n" + panel_rows(2, 4.4);
  if (runs.size() > 1) {  // a row naming the runs by their dashes, above the joints' key
    std::vector<std::pair<std::string, std::string>> dashed;
    const char* marks[] = {"—", "- -", "···", "- ·", "-- --"};
    for (std::size_t i = 0; i < runs.size(); ++i) dashed.push_back({plain_text(std::string(marks[i % 5]) + " " + runs[i].label), "'#000000'"});
    s += "PT = PT-lh(" + gnuplot_number(runs_key_lines(runs)) + "); PH = (PT-PB-PG)/2\n" +
         text_key(dashed, kRunsKeyTop, runs_per_row(runs));
  }
  s += "set grid\nset autoscale xfix\nset key at screen 0.5, screen PT+lh(0.9) center center horizontal maxrows 1 samplen 1.5 font SMALL\n" +
       time_tics(runs);
  s += panel("cw(10)", "1-cw(2.5)", row_bottom(0), row_top(0)) + "unset xlabel\n";
  s += "set ylabel 'θ_d [deg]'\n" + value_tics(runs, {kThetaD1, kThetaD2, kThetaD3}, "PH") + "plot ";
  for (int j = 0; j < 3; ++j) {
    s += std::string(j ? ", " : "") + "$run0" + using_column(kThetaD1 + j) + " title " +
         gnuplot_string("θ_{" + std::to_string(j + 1) + ",d}") + line(static_cast<std::size_t>(j));
  }
  const char* dashes[] = {"1", "2", "3", "4", "5"};
  std::string errors;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    for (int j = 0; j < 3; ++j) {
      const std::string joint = "joint " + std::to_string(j + 1);
      const std::string name = runs.size() > 1 ? plain_text(joint + ", " + runs[i].label) : gnuplot_string(joint);
      errors += std::string(i || j ? ", " : "") + "$run" + std::to_string(i) + using_column(kJointError1 + j) +
                " title " + name + line(static_cast<std::size_t>(j), dashes[i % 5]);
    }
  }
  s += "\n" + panel("cw(10)", "0.5-cw(1)", row_bottom(1), row_top(1)) + "set title 'whole run'\nset xlabel 'time {/:Italic t} [s]'\n";
  // The joints have the colours of the panel above, which names them; the runs their dashes.
  s += "unset key\n";
  s += time_tics(runs, "0.35") + value_tics(runs, {kJointError1, kJointError2, kJointError3}, "PH");
  s += "set ylabel 'θ_d − θ [deg]'\nplot " + errors + "\n";
  s += panel("0.5+cw(7)", "1-cw(2.5)", row_bottom(1), row_top(1)) + settled_panel(runs, errors, true, {kJointError1, kJointError2, kJointError3});
  return {"fig7-joint-angles", "joint angles and errors (Fig. 7)", s, 0.95};
}

// Fig. 8: the joint torques, one row per joint: the whole run, and the settled window.
Figure joint_torques(const std::vector<RunLog>& runs, const std::string& blocks) {
  std::string s = blocks;
  s += "set multiplot title TITLE font BIG\n" + panel_rows(3, 1.1);
  if (runs.size() > 1) s += "PT = PT-lh(" + gnuplot_number(runs_key_lines(runs)) + "); PH = (PT-PB-2*PG)/3\n" + runs_key(runs, kRunsKeyTop);
  s += "set grid\nset autoscale xfix\nunset key\n";
  for (int j = 0; j < 3; ++j) {
    s += j == 2 ? "set format x '%g'\nset xlabel 'time {/:Italic t} [s]'\n" : "set format x ''\nunset xlabel\n";
    s += settled_band(runs, false) + panel("cw(10)", "0.5-cw(1)", row_bottom(j), row_top(j)) +
         (j == 0 ? "set title 'whole run'\n" : "unset title\n");
    s += time_tics(runs, "0.35") + value_tics(runs, {kTau1 + j}, "PH");
    s += "set ylabel " + gnuplot_string("τ_" + std::to_string(j + 1)) + "\nplot " + curves(runs, kTau1 + j) + "\n";
    s += panel("0.5+cw(7)", "1-cw(2.5)", row_bottom(j), row_top(j)) + settled_panel(runs, curves(runs, kTau1 + j), j == 0, {kTau1 + j});
  }
  return {"fig8-joint-torques", "joint torques τ [N·m] (Fig. 8)", s, 1.0};
}

// Fig. 9 (a wall or a hand): the wall's depth, the wall's and the hand's forces, and the wall's
// work against time, for the runs that have them. Its own data blocks $contact<i>.
Figure contact_figure(const std::vector<RunLog>& runs) {
  std::string s;
  std::vector<std::size_t> shown;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (!runs[i].contact) continue;
    shown.push_back(i);
    append_data_block(s, "contact" + std::to_string(i), *runs[i].contact);
  }
  s += "set multiplot title TITLE font BIG\n" + panel_rows(3, 1.1) + "PT = PT+lh(1.3)-lh(" + gnuplot_number(runs_key_lines(runs)) +
       "); PH = (PT-PB-2*PG)/3\n" + runs_key(runs, kRunsKeyTop);
  s += "set grid\n" + time_tics(runs);
  const char* labels[] = {"depth [mm]", "force [N]", "work [mJ]"};
  for (int p = 0; p < 3; ++p) {
    s += p == 2 ? "set format x '%g'\nset xlabel 'time {/:Italic t} [s]'\n" : "set format x ''\nunset xlabel\n";
    s += panel("cw(10)", "1-cw(2.5)", row_bottom(p), row_top(p)) + "set ylabel " + gnuplot_string(labels[p]) + "\n";
    double low = INFINITY, high = -INFINITY;
    for (const std::size_t i : shown) {
      for (int c = p == 0 ? 1 : p == 1 ? 2 : 4; c <= (p == 0 ? 1 : p == 1 ? 3 : 4); ++c) {
        for (const double v : runs[i].contact->columns[static_cast<std::size_t>(c)]) {
          if (std::isfinite(v)) low = std::min(low, v), high = std::max(high, v);
        }
      }
    }
    s += fitted_axis("y", std::min(low, 0.0), high, "PH", kStillSpan);
    s += p == 1 ? "set key top right nobox samplen 1.5 font NOTE\n" : "unset key\n";
    s += "plot ";
    for (std::size_t k = 0; k < shown.size(); ++k) {
      const std::size_t i = shown[k];
      const std::string block = "$contact" + std::to_string(i);
      const std::string who = runs.size() > 1 ? ", " + runs[i].label : "";
      if (k) s += ", ";
      if (p == 0) {
        s += block + " using 1:2 notitle" + line(k);
      } else if (p == 1) {
        // The runs are named by colour above the panels; the key names the two forces by dash.
        s += block + " using 1:3 " + (who.empty() ? "title 'wall'" : "notitle") + line(k) + ", " + block + " using 1:4 " +
             (who.empty() ? "title " + gnuplot_string("hand |{/:Italic F}_h|") : std::string("notitle")) + line(k, "2");
      } else {
        s += block + " using 1:5 notitle" + line(k);
      }
    }
    if (p == 1 && runs.size() > 1) {
      s += ", NaN title 'wall' with lines linewidth 1.5 linecolor rgb '#000000', NaN title " + gnuplot_string("hand |{/:Italic F}_h|") +
           " with lines linewidth 1.5 dashtype 2 linecolor rgb '#000000'";
    }
    s += p == 0 ? ", 0 notitle with lines linewidth 1 linecolor rgb '#888888'\n" : "\n";
  }
  return {"fig9-contact", "contact with the wall", s + "unset multiplot\n", 1.15};
}

// Every leaf of a config as "path" -> its value as text ("controller.kp" -> "50", arrays whole).
void flatten(const nlohmann::json& node, const std::string& path, std::map<std::string, std::string>& leaves) {
  if (node.is_object()) {
    for (const auto& [key, value] : node.items()) flatten(value, path.empty() ? key : path + "." + key, leaves);
    return;
  }
  if (node.is_number_float()) {
    leaves[path] = gnuplot_number(node.get<double>(), "%.10g");  // 1900, not 1900.0
  } else {
    leaves[path] = node.is_string() ? node.get<std::string>() : node.dump();
  }
}

// The config settings in which runs differ (where they were written to excluded), in path order.
std::vector<std::string> differing_settings(const std::vector<std::map<std::string, std::string>>& leaves) {
  std::set<std::string> paths;
  for (const auto& run : leaves) {
    for (const auto& entry : run) paths.insert(entry.first);
  }
  std::vector<std::string> differing;
  for (const std::string& path : paths) {
    if (path.rfind("output.", 0) == 0 || path == "$schema" || path == "description") continue;
    auto value = [&](const std::map<std::string, std::string>& run) {
      const auto it = run.find(path);
      return it == run.end() ? std::string("(not set)") : it->second;
    };
    if (std::any_of(leaves.begin(), leaves.end(), [&](const auto& run) { return value(run) != value(leaves.front()); })) {
      differing.push_back(path);
    }
  }
  return differing;
}

// Legend names, unique: what differs between the runs' configs ("controller.kp = 50", the --set
// values), else the config's file stem (with the controller when those differ), else the
// folder's name, else numbered.
void make_labels_unique(std::vector<RunLog>& runs) {
  auto unique = [&] {
    std::map<std::string, int> count;
    for (const RunLog& run : runs) ++count[run.label];
    return std::all_of(count.begin(), count.end(), [](const auto& entry) { return entry.second == 1; });
  };
  if (runs.size() < 2) return;
  const bool configs = std::all_of(runs.begin(), runs.end(), [](const RunLog& run) { return run.config.is_object(); });
  if (configs) {
    std::vector<std::map<std::string, std::string>> leaves(runs.size());
    for (std::size_t i = 0; i < runs.size(); ++i) flatten(runs[i].config, "", leaves[i]);
    const std::vector<std::string> differing = differing_settings(leaves);
    // A different config file often differs in many settings: its name says it better.
    const bool one_file = std::all_of(runs.begin(), runs.end(), [&](const RunLog& run) { return run.config_name == runs.front().config_name; });
    if (!differing.empty() && (one_file || differing.size() <= 2)) {
      constexpr std::size_t kShown = 3;
      for (std::size_t i = 0; i < runs.size(); ++i) {
        std::string label;
        for (std::size_t k = 0; k < std::min(kShown, differing.size()); ++k) {
          const auto it = leaves[i].find(differing[k]);
          label += (k ? ", " : "") + differing[k] + " = " + (it == leaves[i].end() ? "(not set)" : it->second);
        }
        if (differing.size() > kShown) label += ", +" + std::to_string(differing.size() - kShown) + " more";
        runs[i].label = label;
      }
      if (unique()) return;
    }
  }
  // Runs under different controllers say which (the computed torque vs PD comparison).
  const bool controllers_differ = std::any_of(runs.begin(), runs.end(), [&](const RunLog& run) {
    return run.controller != runs.front().controller;
  });
  for (RunLog& run : runs) {
    run.label = fs::path(run.config_name).stem().string() +
                (controllers_differ && !run.controller.empty() ? " (" + run.controller + ")" : "");
  }
  if (unique()) return;
  for (RunLog& run : runs) run.label = run.file.parent_path().filename().string();
  if (unique()) return;
  for (std::size_t i = 0; i < runs.size(); ++i) runs[i].label = "run " + std::to_string(i + 1);
}

}  // namespace

const std::vector<std::string>& contact_plot_columns() {
  static const std::vector<std::string> columns{"wall_penetration", "wall_force", "wall_work",
                                                "hand_force_x", "hand_force_y", "hand_force_z"};
  return columns;
}

const std::vector<std::string>& run_plot_columns() {
  static const std::vector<std::string> columns{
      "t",        "theta1",   "theta2",   "theta3", "tau1", "tau2", "tau3", "theta1_d",
      "theta2_d", "theta3_d", "x",        "y",      "z",    "x_d",  "y_d",  "z_d"};
  return columns;
}

namespace {

// Reads the log row by row into its decimated blocks: constant memory for a log of any length.
void read_decimated(RunLog& run) {
  CsvRowReader reader(run.file, run_plot_columns(), contact_plot_columns());
  // run_row reads the row by LogColumn: the required columns come first, in run_plot_columns() order.
  if (reader.index("theta1") != kLogTheta1 || reader.index("tau1") != kLogTau1 || reader.index("theta1_d") != kLogThetaD1 ||
      reader.index("x") != kLogX || reader.index("x_d") != kLogXd) {
    throw std::logic_error("run_plot_columns() and LogColumn disagree");
  }
  const int depth = reader.index("wall_penetration");
  const bool contact = depth >= 0;
  int force = -1, work = -1, hand[3] = {-1, -1, -1};
  if (contact) {
    force = reader.index("wall_force");
    work = reader.index("wall_work");
    for (int k = 0; k < 3; ++k) hand[k] = reader.index(std::string("hand_force_") + "xyz"[k]);
    if (force < 0 || work < 0 || hand[0] < 0 || hand[1] < 0 || hand[2] < 0) {
      throw InputError(run.file.string() + ":1: has wall_penetration but not all of wall_force, wall_work, hand_force_x..z");
    }
  }
  StreamingEnvelope data(kColumnCount, kMaxPlotRows), contact_data(5, kMaxPlotRows);
  StreamingStride path(4, kMaxPlotRows);
  double row[kColumnCount];
  double low[4] = {0, 0, 0, 0}, high[4] = {0, 0, 0, 0};  // y, y_d, z, z_d [m]
  double previous_t = 0;
  while (reader.next()) {
    const double* log = reader.values();
    if (run.rows > 0 && !(log[kLogT] > previous_t)) {
      throw InputError(run.file.string() + ":" + std::to_string(reader.line()) + ": column t = " + format_number(log[kLogT], 10) +
                       ": must be greater than the previous row's " + format_number(previous_t, 10));
    }
    if (run.rows % 65536 == 0) throw_if_interrupted("plot");
    previous_t = log[kLogT];
    run_row(log, row);
    data.add(row);
    const double yz[4] = {row[kY - 1], row[kZ - 1], row[kYd - 1], row[kZd - 1]};
    path.add(yz);
    const double spans[4] = {yz[0], yz[2], yz[1], yz[3]};
    for (int k = 0; k < 4; ++k) {
      low[k] = run.rows == 0 ? spans[k] : std::min(low[k], spans[k]);
      high[k] = run.rows == 0 ? spans[k] : std::max(high[k], spans[k]);
    }
    if (contact) {
      const double fx = log[hand[0]], fy = log[hand[1]], fz = log[hand[2]];
      const double c[5] = {log[kLogT], kMillimetres * log[depth], log[force], std::sqrt(fx * fx + fy * fy + fz * fz),
                           1e3 * log[work]};  // [mJ]
      contact_data.add(c);
    }
    ++run.rows;
  }
  if (run.rows < 2) throw InputError(run.file.string() + ": expected at least 2 rows of samples, got " + std::to_string(run.rows));
  run.last_t_s = previous_t;
  run.span_y_m = std::max(high[0] - low[0], high[1] - low[1]);
  run.span_z_m = std::max(high[2] - low[2], high[3] - low[3]);
  run.data = data.finish();
  run.path = path.finish();
  if (contact) run.contact = contact_data.finish();
}

}  // namespace

RunLog read_run_log(const fs::path& log_or_folder) {
  std::error_code error;
  RunLog run;
  run.file = fs::is_directory(log_or_folder, error) ? run_log_in(log_or_folder) : log_or_folder;
  if (!fs::exists(run.file, error)) {
    throw InputError(run.file.string() + ": no such file (expected a run's log.csv or log.csv.gz, or the folder holding it)");
  }
  read_decimated(run);
  run.config_name = run.file.string();
  const fs::path summary_file = run.file.parent_path() / "summary.json";
  if (fs::is_regular_file(summary_file, error)) {
    const nlohmann::json summary = read_json_file(summary_file);
    if (summary.contains("config_file") && summary["config_file"].is_string()) {
      run.config_name = summary["config_file"].get<std::string>();
    }
    const nlohmann::json* tracking = summary.contains("tracking_error_m") ? &summary["tracking_error_m"] : nullptr;
    if (tracking && tracking->contains("settle_time") && (*tracking)["settle_time"].is_number()) {
      run.settle_time_s = (*tracking)["settle_time"].get<double>();
    }
    if (summary.contains("status") && summary["status"].is_string()) run.status = summary["status"].get<std::string>();
    const nlohmann::json controller = summary.value("/config/controller/type"_json_pointer, nlohmann::json());
    if (controller.is_string()) run.controller = controller.get<std::string>();
    if (summary.contains("config") && summary["config"].is_object()) run.config = summary["config"];
  }
  run.label = fs::path(run.config_name).stem().string();
  return run;
}

std::vector<Figure> run_figures(std::vector<RunLog> runs) {
  if (runs.empty()) throw InputError("plot: expected at least one log");
  make_labels_unique(runs);
  std::string note;
  const std::string blocks = run_blocks(runs, note);
  const std::string corner = corner_note({note});
  // The data blocks are defined once, with the first figure; gnuplot keeps them across `reset`.
  std::vector<Figure> figures{x_tracking(runs, blocks), yz_path(runs, ""), cartesian_errors(runs, ""),
                              joint_angles(runs, ""), joint_torques(runs, "")};
  for (Figure& figure : figures) figure.commands = corner + figure.commands;
  if (std::any_of(runs.begin(), runs.end(), [](const RunLog& run) { return run.contact.has_value(); })) {
    figures.push_back(contact_figure(runs));
  }
  return figures;
}

}  // namespace delta
