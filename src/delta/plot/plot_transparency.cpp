// A transparency measurement (transparency.csv) drawn as a Bode figure (docs/plotting.md): for
// each direction, |Z| [dB re 1 N·s/m] above and its phase [deg] below against frequency, the felt
// impedance as configured and without compensation beside the rendered environment's.
#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "delta/errors.hpp"
#include "delta/plot/plot.hpp"

namespace delta {

namespace {

std::string direction_text(const std::tuple<double, double, double>& d) {
  const auto [x, y, z] = d;
  if (x == 1 && y == 0 && z == 0) return "along x";
  if (x == 0 && y == 1 && z == 0) return "along y";
  if (x == 0 && y == 0 && z == 1) return "along z";
  return "along (" + gnuplot_number(x, "%.3g") + ", " + gnuplot_number(y, "%.3g") + ", " + gnuplot_number(z, "%.3g") + ")";
}

}  // namespace

std::vector<Figure> transparency_figures(const CsvRecords& table) {
  const char* needed[] = {"direction_x", "direction_y", "direction_z", "compensated", "frequency_hz",
                          "felt_db",     "felt_deg",    "rendered_db", "rendered_deg"};
  std::map<std::string, int> column;
  for (const char* name : needed) {
    column[name] = table.find(name);
    if (column[name] < 0) throw InputError(table.source + ":1: missing column " + std::string(name) + " (expected delta-sim transparency's transparency.csv)");
  }
  if (table.rows.empty()) throw InputError(table.source + ": no rows");
  // Rows by direction (in the order they first appear), then compensated or not.
  using Direction = std::tuple<double, double, double>;
  std::vector<Direction> directions;
  std::map<std::pair<std::size_t, bool>, std::vector<std::size_t>> rows;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const Direction d{csv_number(table, r, column["direction_x"]), csv_number(table, r, column["direction_y"]),
                      csv_number(table, r, column["direction_z"])};
    std::size_t index = 0;
    while (index < directions.size() && directions[index] != d) ++index;
    if (index == directions.size()) directions.push_back(d);
    const bool compensated = csv_number(table, r, column["compensated"]) == 1;
    rows[{index, compensated}].push_back(r);
  }
  const std::size_t panels = directions.size();
  // One row per direction: the magnitude on the left, the phase on the right; the key at the foot.
  std::string s = corner_note({"|Z| in dB re 1 N·s/m"});
  s += "set multiplot layout " + std::to_string(panels) + ",2 rowsfirst title TITLE font BIG margins cw(10),1-cw(3.5)," +
                  "lh(6.8)," + panels_top() + "-lh(1.3) spacing cw(13),lh(2.4)\n";
  s += text_key({{"'● felt'", series_colour(0)}, {"'■ uncompensated'", series_colour(1)}, {"'- - rendered'", "'#000000'"}}, "lh(1.8)");
  s += "unset key\n";
  s += "set logscale x\nset grid xtics mxtics ytics lc rgb '#dddddd'\nset tics out nomirror\nset mxtics 10\n";
  s += "set format x '%g'\n";
  double low = INFINITY, high = -INFINITY;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const double f = csv_number(table, r, column["frequency_hz"]);
    if (f > 0) low = std::min(low, f), high = std::max(high, f);
  }
  if (!(high > low)) low = std::isfinite(low) ? low / 2 : 0.1, high = std::isfinite(high) ? high * 2 : 10;
  s += "set xrange [" + gnuplot_number(low / 1.15) + ":" + gnuplot_number(high * 1.15) + "]\n";
  int block = 0;
  for (std::size_t p = 0; p < panels; ++p) {
    // The data: frequency, felt (configured), felt (without), rendered; magnitude then phase.
    std::string names[3];
    const struct {
      bool compensated;
      const char* db;
      const char* deg;
    } series[] = {{true, "felt_db", "felt_deg"}, {false, "felt_db", "felt_deg"}, {true, "rendered_db", "rendered_deg"}};
    bool rendered = false;
    for (int k = 0; k < 3; ++k) {
      const auto found = rows.find({p, series[k].compensated});
      if (found == rows.end()) continue;
      names[k] = "$t" + std::to_string(block++);
      s += names[k] + " << EOD\n";
      for (std::size_t r : found->second) {
        const double db = csv_number(table, r, column[series[k].db]), deg = csv_number(table, r, column[series[k].deg]);
        if (k == 2 && std::isfinite(db)) rendered = true;
        s += gnuplot_number(csv_number(table, r, column["frequency_hz"]), "%.10g") + " " +
             (std::isfinite(db) ? gnuplot_number(db, "%.10g") : "NaN") + " " + (std::isfinite(deg) ? gnuplot_number(deg, "%.10g") : "NaN") + "\n";
      }
      s += "EOD\n";
    }
    if (!rendered) names[2].clear();  // free space: nothing rendered to draw
    for (int half = 0; half < 2; ++half) {
      const char* using_columns = half == 0 ? "1:2" : "1:3";
      s += "set title " + gnuplot_string(direction_text(directions[p])) + " font SMALL\n";
      s += half == 0 ? "set ylabel '|{/:Italic Z}| [dB]'\nset yrange [*:*]\nset ytics autofreq\n"
                     : "set ylabel 'phase [deg]'\nset yrange [-180:180]\nset ytics 90\n";
      s += p + 1 == panels ? "set xlabel '{/:Italic f} [Hz]'\nset format x '%g'\n" : "unset xlabel\nset format x ''\n";
      std::string plot = "plot ";
      std::string comma;
      if (!names[0].empty()) {
        plot += names[0] + " using " + using_columns + " with linespoints pt 7 ps 0.6 lw 2 lc rgb " + series_colour(0) + " title 'felt'";
        comma = ", ";
      }
      if (!names[1].empty()) {
        plot += comma + names[1] + " using " + using_columns + " with linespoints pt 5 ps 0.5 lw 1.5 lc rgb " + series_colour(1) +
                " title 'felt, uncompensated'";
        comma = ", ";
      }
      if (!names[2].empty()) plot += comma + names[2] + " using " + using_columns + " with lines dt 2 lw 1.5 lc rgb 'black' title 'rendered'";
      s += plot + "\n";
    }
  }
  s += "unset multiplot\n";
  return {{"transparency-bode", "felt impedance {/:Italic Z} = {/:Italic F}/{/:Italic v}", s,
           0.3 + 0.4 * static_cast<double>(panels)}};
}

}  // namespace delta
