// A sweep's results.csv drawn (docs/plotting.md §3): a metric against one swept parameter (a line)
// or two (a heat map with the values in the cells, or a coloured scatter when not a grid).
#include <algorithm>
#include <cctype>
#include <map>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <set>

#include "delta/errors.hpp"
#include "delta/io/schemas.hpp"
#include "delta/plot/plot.hpp"

namespace delta {

namespace {

// How a metric column is shown: its name on an axis and the factor from its SI value.
struct MetricDisplay {
  std::string label;
  double scale = 1;
  bool typeset = true;  // our own text (enhanced markup); false: a column name from the file, drawn as it is
};

// A label for a title or an axis: typeset text of ours, or a name from a file drawn as it is.
std::string label_text(const std::string& text, bool typeset) { return typeset ? gnuplot_string(text) : plain_text(text); }

// "tau_max" -> "τ_{max}", "m_lp" -> "m_{lp}", "K_p" -> "K_p": a schema's symbol as enhanced text.
std::string typeset_symbol(const std::string& symbol) {
  static const std::pair<const char*, const char*> greek[] = {{"alpha", "α"}, {"tau", "τ"}, {"theta", "θ"}, {"phi", "φ"},
                                                               {"omega", "ω"}, {"zeta", "ζ"}, {"mu", "μ"}};
  std::string base = symbol, subscript;
  if (const std::size_t underscore = symbol.find('_'); underscore != std::string::npos) {
    base = symbol.substr(0, underscore), subscript = symbol.substr(underscore + 1);
  }
  for (const auto& [name, letter] : greek) {
    if (base == name) base = letter;
  }
  if (subscript.empty()) return base;
  return base + "_" + (subscript.size() == 1 ? subscript : "{" + subscript + "}");
}

// "N*m/rad" -> "N·m/rad", "m/s^2" stays (enhanced text draws s²).
std::string typeset_unit(std::string unit) {
  std::replace(unit.begin(), unit.end(), '*', '\x01');
  std::string out;
  for (const char c : unit) out += c == '\x01' ? std::string("·") : std::string(1, c);
  return out;
}

// A swept parameter's axis label from the config schema's description ("m_lp, each of the six long
// rods [kg]; default 0.03" -> "m_{lp} [kg]"): its symbol and its unit. Parameters the schema does
// not describe are drawn by their path, as they are. `controller.kp[0]` is described by controller.kp.
struct ParameterLabel {
  std::string text;
  bool typeset = false;
};

ParameterLabel parameter_label(const std::string& name) {
  static const std::vector<std::pair<std::string, std::string>> keys = schema_keys(SchemaId::config);
  const std::string path = name.substr(0, name.find('['));
  const auto found = std::find_if(keys.begin(), keys.end(), [&](const auto& key) { return key.first == path; });
  if (found == keys.end()) return {name, false};
  const std::string& description = found->second;
  std::string symbol;
  // The symbol: the first word, when a comma, " (" or " [" follows it.
  const std::size_t space = description.find(' '), comma = description.find(',');
  std::size_t end = std::string::npos;
  if (comma != std::string::npos && comma < space) end = comma;
  if (space != std::string::npos && space < comma && space + 1 < description.size() &&
      (description[space + 1] == '(' || description[space + 1] == '[')) end = space;
  if (end != std::string::npos && end > 0 && end <= 10) symbol = description.substr(0, end);
  for (const char c : symbol) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) symbol.clear();
  }
  std::string unit;
  if (const std::size_t open = description.find('['); open != std::string::npos) {
    const std::size_t close = description.find(']', open);
    if (close != std::string::npos) unit = description.substr(open + 1, close - open - 1);
  }
  if (unit.rfind("docs/", 0) == 0) unit.clear();
  std::string text = symbol.empty() ? path.substr(path.rfind('.') + 1) : typeset_symbol(symbol);
  if (symbol.empty()) std::replace(text.begin(), text.end(), '_', ' ');
  if (name.size() > path.size()) text += " " + name.substr(path.size());  // the index, [0]
  if (!unit.empty()) text += " [" + typeset_unit(unit) + "]";
  return {text, true};
}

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
  if (metric == "rms") return {"rms error [mm]", 1e3};
  if (metric == "max") return {"max error [mm]", 1e3};
  if (metric == "settled_rms") return {"settled rms error [mm]", 1e3};
  if (metric == "settled_max") return {"settled max error [mm]", 1e3};
  if (metric.rfind("max_abs_torque_Nm", 0) == 0 && metric.size() == 18 && metric[17] >= '1' && metric[17] <= '3') {
    return {"max |τ_" + metric.substr(17) + "| [N·m]", 1};
  }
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
  if (metric.rfind("felt_mass_kg_", 0) == 0 && metric.size() == 14) return {"felt mass along " + metric.substr(13) + " [kg]", 1};
  if (metric.rfind("felt_friction_N_", 0) == 0 && metric.size() == 17) return {"felt friction along " + metric.substr(16) + " [N]", 1};
  return {metric, 1, false};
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
  if (table.ok > 0 && table.undefined == table.ok) {  // nothing to draw: say which metric has values
    std::string with_values;
    for (std::size_t c = static_cast<std::size_t>(first_metric); c < results.header.size(); ++c) {
      if (results.header[c] == "error" || results.header[c] == "config_hash") continue;
      const bool any = std::any_of(results.rows.begin(), results.rows.end(), [&](const std::vector<std::string>& row) {
        return row[1] == "ok" && parse_number(row[c]).has_value();
      });
      if (any) with_values += (with_values.empty() ? "" : ", ") + results.header[c];
    }
    const std::string& name = results.header[static_cast<std::size_t>(column)];
    throw InputError(results.source + ": --metric " + name + " is empty in every run" +
                     (name.rfind("settled_", 0) == 0 ? " (each run is shorter than its metrics.settle_time)" : "") +
                     (with_values.empty() ? std::string("; no metric has values") : "; metrics with values: " + with_values + " (e.g. --metric " +
                                                                                           with_values.substr(0, with_values.find(',')) + ")"));
  }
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
  const ParameterLabel label = parameter_label(axis.name);
  std::string s = std::string("set ") + which + "label " + label_text(label.text, label.typeset) + "\n";
  if (!axis.numeric) {
    s += std::string("set ") + which + "tics noenhanced " + axis.tics() + "\n";
    s += std::string("set ") + which + "range [-0.5:" + gnuplot_number(static_cast<double>(axis.categories.size()) - 0.5) + "]\n";
  } else if (logarithmic) {
    s += log_tics(which, axis.positions);
  }
  return s;
}

// A --by curve's key entry: its value (the key's title names the parameter and its unit); a value
// that is not a number as "path = value", as it is.
std::string level_title(const Axis& axis, double level) {
  if (!axis.numeric) return plain_text(axis.name + " = " + axis.categories[static_cast<std::size_t>(level)]);
  return gnuplot_string(gnuplot_number(level, "%.4g"));
}

Figure line_figure(const SweepTable& table, const Axis& x, const Axis* by, const SweepPlotOptions& options,
                   const MetricDisplay& display) {
  // Rows per curve: one curve, or one per level of --by.
  const std::vector<double> levels = by ? by->levels() : std::vector<double>{0};
  std::size_t distinct = 0;  // distinct (x, by) pairs: fewer than the runs when other parameters vary too
  {
    std::set<std::pair<double, double>> pairs;
    for (std::size_t r = 0; r < table.outcomes.size(); ++r) pairs.insert({x.positions[r], by ? by->positions[r] : 0});
    distinct = pairs.size();
  }
  const bool repeated = distinct < table.outcomes.size();
  std::string s;
  for (std::size_t k = 0; k < levels.size(); ++k) {
    // This curve's ok runs (failed and unfinished runs are marked below, once).
    SweepTable ok_only = table;
    for (std::size_t r = 0; r < table.outcomes.size(); ++r) {
      if (by && by->positions[r] != levels[k]) ok_only.outcomes[r] = Outcome::failed;
    }
    s += points_block("ok" + std::to_string(k), x, ok_only, Outcome::ok);
  }
  s += points_block("failed", x, table, Outcome::failed) + points_block("unfinished", x, table, Outcome::not_finished);
  s += corner_note({counts_note(table), repeated ? "other swept parameters vary: points, not a line" : ""});
  s += "set title TITLE font BIG\n";
  s += axis_settings(x, "x", options.log_x && x.numeric);
  s += "set ylabel " + label_text(display.label, display.typeset) + "\nset grid\n";
  if (by) {
    const ParameterLabel label = parameter_label(by->name);
    s += "set key top right box opaque font SMALL samplen 2 title " + label_text(label.text, label.typeset) + "\n";
  } else {
    s += "set key top right box opaque font SMALL samplen 2\n";
  }
  if (options.log_y) {
    s += log_tics("y", table.metric);
  } else {
    double low = INFINITY, high = -INFINITY;
    for (const double v : table.metric) {
      if (std::isfinite(v)) low = std::min(low, v), high = std::max(high, v);
    }
    s += fitted_tics("y", low, high, "0.6");
  }
  s += "set y2range [0:1]\nunset y2tics\nset autoscale fix\nset offsets graph 0.04, graph 0.04, graph 0.1, graph 0.1\n";
  s += "plot ";
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const std::string title = by ? level_title(*by, levels[k]) : "'ok'";
    s += std::string(k ? ", \\\n  " : "") + "$ok" + std::to_string(k) + " using 1:2 title " + title + " with " +
         (repeated ? "points" : "linespoints") + " pointtype " + std::to_string(by ? 5 + 2 * static_cast<int>(k % 4) : 7) +
         " pointsize 1.1 linewidth 1.5 linecolor rgb " + series_colour(k);
  }
  s += marks(table, false);
  return {"sweep-" + options.metric, "parameter sweep, " + std::to_string(table.outcomes.size()) + " runs", s + "\n", 0.75};
}

// A heat map's cell edges along one axis: halfway between neighbouring levels (geometrically on a
// logarithmic axis), the end cells as wide as their neighbours; categories at 0, 1, 2 ...
std::vector<double> cell_edges(const std::vector<double>& levels, bool logarithmic) {
  const std::size_t n = levels.size();
  auto middle = [&](double a, double b) { return logarithmic ? std::sqrt(a * b) : 0.5 * (a + b); };
  std::vector<double> edges(n + 1);
  for (std::size_t i = 1; i < n; ++i) edges[i] = middle(levels[i - 1], levels[i]);
  if (n == 1) {
    edges[0] = logarithmic ? levels[0] / 1.5 : levels[0] - 0.5 * std::max(1e-12, std::abs(levels[0]) * 0.2);
    edges[1] = logarithmic ? levels[0] * 1.5 : 2 * levels[0] - edges[0];
    return edges;
  }
  edges[0] = logarithmic ? levels[0] * levels[0] / edges[1] : 2 * levels[0] - edges[1];
  edges[n] = logarithmic ? levels[n - 1] * levels[n - 1] / edges[n - 1] : 2 * levels[n - 1] - edges[n - 1];
  return edges;
}

Figure heat_map(const SweepTable& table, const Axis& x, const Axis& y, const SweepPlotOptions& options,
                const MetricDisplay& display) {
  const std::vector<double> xs = x.levels(), ys = y.levels();
  const bool log_x = options.log_x && x.numeric && xs.front() > 0, log_y = options.log_y && y.numeric && ys.front() > 0;
  const bool log_c = options.log_c && std::all_of(table.metric.begin(), table.metric.end(), [](double v) { return std::isnan(v) || v > 0; });
  const std::vector<double> x_edges = cell_edges(xs, log_x), y_edges = cell_edges(ys, log_y);
  auto index = [](const std::vector<double>& levels, double v) {
    return static_cast<std::size_t>(std::lower_bound(levels.begin(), levels.end(), v) - levels.begin());
  };
  // Cells at their values (a real axis; categories at 0, 1, 2 ...), each labelled with its value;
  // runs without a value in grey.
  std::string cells = "$cells << EOD\n", empty = "$empty << EOD\n", labels = "$labels << EOD\n";
  for (std::size_t r = 0; r < table.outcomes.size(); ++r) {
    const std::size_t i = index(xs, x.positions[r]), j = index(ys, y.positions[r]);
    const std::string at = gnuplot_number(x.positions[r], "%.10g") + " " + gnuplot_number(y.positions[r], "%.10g");
    const std::string box = at + " " + gnuplot_number(x_edges[i], "%.10g") + " " + gnuplot_number(x_edges[i + 1], "%.10g") + " " +
                            gnuplot_number(y_edges[j], "%.10g") + " " + gnuplot_number(y_edges[j + 1], "%.10g");
    const double v = table.metric[r];
    (std::isnan(v) ? empty : cells) += box + (std::isnan(v) ? std::string() : " " + gnuplot_number(v, "%.10g")) + "\n";
    const std::string text = table.outcomes[r] == Outcome::failed ? "failed"
                             : table.outcomes[r] == Outcome::not_finished ? "not run"
                             : std::isnan(v) ? "n/a" : gnuplot_number(v, "%.2g");
    labels += at + " \"" + text + "\"\n";  // a quoted field of a data block is one column
  }
  std::string s = cells + "EOD\n" + empty + "0 0 0 0 0 0\nEOD\n" + labels + "EOD\n";
  s += corner_note({counts_note(table), options.log_c && !log_c ? "--log c needs positive values: linear colours" : ""});
  s += "set title TITLE font BIG\n";
  for (const auto& [axis, which, levels, logarithmic] :
       {std::make_tuple(&x, "x", &xs, log_x), std::make_tuple(&y, "y", &ys, log_y)}) {
    const ParameterLabel label = parameter_label(axis->name);
    s += std::string("set ") + which + "label " + label_text(label.text, label.typeset) + "\n";
    if (!axis->numeric) {
      s += std::string("set ") + which + "tics noenhanced " + axis->tics() + "\n";
    } else if (logarithmic) {
      s += std::string("set logscale ") + which + "\n";
    }
    std::string tics = "(";  // a tic at every level when there are few, else gnuplot's
    for (std::size_t i = 0; i < levels->size(); ++i) tics += std::string(i ? ", " : "") + gnuplot_number((*levels)[i], "%.10g");
    if (axis->numeric && levels->size() <= 8) s += std::string("set ") + which + "tics " + tics + ")\n";
    if (std::string(which) == "x" && levels->size() > 4) s += "set xtics rotate by 45 right\n";
  }
  s += "set xrange [" + gnuplot_number(x_edges.front(), "%.10g") + ":" + gnuplot_number(x_edges.back(), "%.10g") + "]\n";
  s += "set yrange [" + gnuplot_number(y_edges.front(), "%.10g") + ":" + gnuplot_number(y_edges.back(), "%.10g") + "]\n";
  s += "set cblabel " + label_text(display.label, display.typeset) + "\nset palette defined (0 '#fff7ec', 0.5 '#fdbb84', 1 '#e34a33')\n";
  if (log_c) s += log_tics("cb", table.metric) + "set format cb '%g'\n";
  // The values in the cells, in a font that fits a cell's width (5 characters).
  s += "CELLFONT = sprintf(',%g', (0.85*FS < 0.45*W/" + std::to_string(xs.size()) + "/(4*0.6) ? 0.85*FS : 0.45*W/" +
       std::to_string(xs.size()) + "/(4*0.6)))\n";
  s += "set tics out nomirror\nunset key\n";
  s += "plot $cells using 1:2:3:4:5:6:7 with boxxyerror fillstyle solid 1.0 noborder linecolor palette, \\\n"
       "  $empty using 1:2:3:4:5:6 with boxxyerror fillstyle solid 1.0 noborder linecolor rgb '#dddddd', \\\n"
       "  $labels using 1:2:3 with labels font CELLFONT textcolor rgb '#000000'\n";
  return {"sweep-" + options.metric, "parameter sweep, " + std::to_string(table.outcomes.size()) + " runs", s, 0.8};
}

Figure scatter(const SweepTable& table, const Axis& x, const Axis& y, const SweepPlotOptions& options,
               const MetricDisplay& display) {
  std::string s = points_block("ok", x, table, Outcome::ok, &y) + points_block("failed", x, table, Outcome::failed, &y) +
                  points_block("unfinished", x, table, Outcome::not_finished, &y);
  s += corner_note({counts_note(table), "not a grid: each run a point, coloured by its value"});
  s += "set title TITLE font BIG\n";
  s += axis_settings(x, "x", options.log_x && x.numeric) + axis_settings(y, "y", options.log_y && y.numeric);
  s += "set cblabel " + label_text(display.label, display.typeset) + "\nset palette defined (0 '#fdd49e', 0.5 '#fc8d59', 1 '#7f0000')\n";
  if (options.log_c) s += log_tics("cb", table.metric) + "set format cb '%g'\n";
  s += "set grid\nset offsets graph 0.03, graph 0.03, graph 0.03, graph 0.03\n";
  s += table.failed || table.not_finished ? "set key top left box opaque font SMALL\n" : "unset key\n";
  s += "plot $ok using 1:2:3 title 'ok' with points pointtype 7 pointsize 1.3 palette";
  s += marks(table, true);
  return {"sweep-" + options.metric, "parameter sweep, " + std::to_string(table.outcomes.size()) + " runs", s + "\n", 0.8};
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
  if (options.x.empty() && y_name.empty() && options.by.empty() && table.parameters.size() == 2) y_name = table.parameters[1];
  const Axis x = axis_of(results, column_of(x_name, "--x"));
  if (!options.by.empty()) {
    if (!y_name.empty()) throw InputError("--by " + options.by + ": draws curves against --x; it does not go with --y");
    if (options.by == x_name) throw InputError("--by " + options.by + ": is also --x; choose two different parameters");
    const Axis by = axis_of(results, column_of(options.by, "--by"));
    constexpr std::size_t kMaxCurves = 12;
    if (by.levels().size() > kMaxCurves) {
      throw InputError("--by " + options.by + ": has " + std::to_string(by.levels().size()) + " values; at most " +
                       std::to_string(kMaxCurves) + " curves are drawn (use a heat map: --y " + options.by + ")");
    }
    return {line_figure(table, x, &by, options, display)};
  }
  if (y_name.empty()) return {line_figure(table, x, nullptr, options, display)};
  const Axis y = axis_of(results, column_of(y_name, "--y"));
  if (y_name == x_name) throw InputError("--y " + y_name + ": is also --x; choose two different parameters");
  return {is_grid(x, y) ? heat_map(table, x, y, options, display) : scatter(table, x, y, options, display)};
}

}  // namespace delta
