// Figures of an identification report (docs/plotting.md §2): the models' torques re-evaluated on
// the logs the report names, their residuals, and the rod-split estimates.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <system_error>

#include "delta/commands/identify_command.hpp"
#include "delta/errors.hpp"
#include "delta/identify/identification_data.hpp"
#include "delta/identify/identify.hpp"
#include "delta/plot/plot.hpp"

namespace delta {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

// The report's models in the order they are discussed: the paper's, then the fitted ones, then the rigid body.
const std::vector<std::string> kModelOrder{"paper_split", "fitted_split", "fitted_split_pair", "free_lumped", "rigid_body"};

const Json& member(const Json& object, const std::string& key, const std::string& where) {
  if (!object.is_object() || !object.contains(key)) {
    throw InputError(where + ": missing `" + key + "` (expected a report written by delta-sim identify; run identify again)");
  }
  return object[key];
}

double number_at(const Json& object, const std::string& key, const std::string& where) {
  const Json& value = member(object, key, where);
  if (!value.is_number()) throw InputError(where + ": `" + key + "` must be a number");
  return value.get<double>();
}

Mechanism mechanism_of(const Json& report, const std::string& source) {
  const Json& mechanism = member(report, "mechanism", source);
  const Json& geometry = member(mechanism, "geometry", source + ": mechanism");
  GeometryParameters parameters;
  const std::string where = source + ": mechanism.geometry";
  parameters.base_radius = number_at(geometry, "base_radius", where);
  parameters.platform_radius = number_at(geometry, "platform_radius", where);
  parameters.disk_radius = number_at(geometry, "disk_radius", where);
  parameters.rod_length = number_at(geometry, "rod_length", where);
  const Json& angles = member(geometry, "arm_angles_deg", where);
  if (!angles.is_array() || angles.size() != 3) throw InputError(where + ".arm_angles_deg: expected 3 numbers");
  for (std::size_t i = 0; i < 3; ++i) parameters.arm_angles_deg[i] = angles[i].get<double>();
  Mechanism result;
  result.geometry = make_geometry(parameters);
  result.gravity = number_at(mechanism, "gravity", source + ": mechanism");
  result.coulomb_velocity = number_at(mechanism, "coulomb_velocity", source + ": mechanism");
  return result;
}

// How identify read its logs: the window asked for and the derivative source.
LogReadOptions read_options_of(const Json& report, const std::string& source) {
  LogReadOptions options;
  const Json& window = report.contains("requested_window") ? report["requested_window"] : member(report, "window", source);
  if (window.is_array() && window.size() == 2) {
    if (window[0].is_number()) options.from_s = window[0].get<double>();
    if (window[1].is_number()) options.to_s = window[1].get<double>();
  }
  const Json& derivatives = member(report, "derivatives", source);
  if (derivatives.value("source", "") == "savitzky_golay") {
    options.estimate_derivatives = true;
    options.differentiator.half_width = static_cast<int>(number_at(derivatives, "half_width", source + ": derivatives"));
    options.differentiator.order = static_cast<int>(number_at(derivatives, "order", source + ": derivatives"));
  }
  options.minimum_samples = 2;
  return options;
}

// A file a report names (`what` it is, for the message): as recorded (relative to the working
// folder), else beside the report.
fs::path locate_file(const std::string& recorded, const fs::path& report_file, const std::string& what) {
  std::error_code error;
  const fs::path path(recorded);
  if (fs::is_regular_file(path, error)) return path;
  std::vector<fs::path> tried{path};
  if (path.is_relative()) tried.push_back(report_file.parent_path() / path);
  tried.push_back(report_file.parent_path() / path.filename());
  for (const fs::path& candidate : tried) {
    if (fs::is_regular_file(candidate, error)) return candidate;
  }
  std::string list;
  for (const fs::path& candidate : tried) list += (list.empty() ? "" : ", ") + candidate.string();
  throw InputError(report_file.string() + ": " + what + ", " + recorded + ", is not there (tried " + list +
                   "); plot re-evaluates the models on the log");
}

fs::path locate_log(const std::string& recorded, const fs::path& report_file) {
  return locate_file(recorded, report_file, "the log it was fitted on");
}

ModelFit model_of(const Json& models, const std::string& name, const std::string& source) {
  const Json& parameters = member(member(models, name, source + ": models"), "parameters", source + ": models." + name);
  ModelFit model;
  model.name = name;
  const auto& info = parameter_info();
  for (int j = 0; j < kParameterCount; ++j) {
    model.parameters[j] = number_at(parameters, std::string(info[static_cast<std::size_t>(j)].name),
                                    source + ": models." + name + ".parameters");
  }
  model.rod_coupling = parameters.contains("k") ? number_at(parameters, "k", source + ": models." + name + ".parameters") : 0.0;
  return model;
}

TorquePredictions predict(const fs::path& log, const Mechanism& mechanism, const LogReadOptions& options,
                          const std::vector<ModelFit>& models) {
  const IdentificationSamples samples = read_identification_log(log, options);
  const RegressionData data = build_regression(samples, mechanism);
  const std::size_t n = samples.size();
  TorquePredictions result;
  result.log = log.string();
  result.t = samples.t;
  result.tau.assign(3, std::vector<double>(n));
  for (std::size_t k = 0; k < n; ++k) {
    for (int i = 0; i < 3; ++i) result.tau[static_cast<std::size_t>(i)][k] = samples.tau[k][i];
  }
  for (const ModelFit& model : models) {
    const Eigen::VectorXd predicted = data.design * model.parameters + model.rod_coupling * data.coupling;
    std::vector<std::vector<double>> joints(3, std::vector<double>(n));
    for (std::size_t k = 0; k < n; ++k) {
      for (std::size_t i = 0; i < 3; ++i) joints[i][k] = predicted[static_cast<Eigen::Index>(3 * k + i)];
    }
    result.models.push_back(model.name);
    result.predicted.push_back(std::move(joints));
  }
  return result;
}

// Room above the panels for the legend row.


double rms(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += (a[k] - b[k]) * (a[k] - b[k]);
  return a.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(a.size()));
}

// A row of NaN (a break in every curve) wherever the time column jumps by more than 1.5 times its
// median step: the gaps of a recording, where identify differentiated the segments apart.
void break_lines_at_gaps(PlotData& data) {
  std::vector<double>& t = data.columns.front();
  if (t.size() < 3) return;
  std::vector<double> steps(t.size() - 1);
  for (std::size_t k = 1; k < t.size(); ++k) steps[k - 1] = t[k] - t[k - 1];
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  const double typical = steps[steps.size() / 2];
  for (std::size_t k = t.size() - 1; k >= 1; --k) {
    if (!(t[k] - t[k - 1] > 1.5 * typical)) continue;
    const double middle = 0.5 * (t[k] + t[k - 1]);
    for (std::size_t c = 0; c < data.columns.size(); ++c) {
      auto& column = data.columns[c];
      column.insert(column.begin() + static_cast<std::ptrdiff_t>(k), c == 0 ? middle : std::nan(""));
    }
  }
}

// Measured and predicted torques, and the residuals (prediction − measurement), of one log.
std::vector<Figure> torque_figures(const TorquePredictions& p, const std::string& prefix, const std::string& title) {
  const std::size_t models = p.models.size();
  // Block columns: t, τ1..3, then per model its τ̂1..3, then per model its residuals [mN·m].
  std::vector<std::vector<double>> columns{p.t, p.tau[0], p.tau[1], p.tau[2]};
  for (const auto& joints : p.predicted) columns.insert(columns.end(), joints.begin(), joints.end());
  for (const auto& joints : p.predicted) {
    for (std::size_t i = 0; i < 3; ++i) {
      std::vector<double> residual(p.t.size());
      for (std::size_t k = 0; k < p.t.size(); ++k) residual[k] = 1e3 * (joints[i][k] - p.tau[i][k]);
      columns.push_back(std::move(residual));
    }
  }
  PlotData data = decimate_envelope(std::move(columns), kMaxPlotRows);
  break_lines_at_gaps(data);
  std::string block_script;
  std::string block = prefix + "torques";  // a data block's name: letters, digits and underscores
  std::replace(block.begin(), block.end(), '-', '_');
  append_data_block(block_script, block, data);
  const std::string note = corner_note({decimation_note(data), "log: " + p.log});
  double last = 0;
  for (const double t : p.t) last = std::isfinite(t) ? std::max(last, t) : last;
  const std::string tics = fitted_tics("x", p.t.empty() ? 0 : p.t.front(), last, "0.8", 4);
  auto column = [](std::size_t c) { return std::to_string(c + 1); };

  std::string torques = block_script + note + stacked_panels(3, 10, text_key_rows(models + 1) + 0.4);
  std::string residuals = note + stacked_panels(3, 10, text_key_rows(models) + 0.4);
  // One legend for the three panels, in rows under the title.
  for (std::string* script : {&torques, &residuals}) {
    *script += "set grid\nunset key\nset format x ''\n" + tics;
  }
  // One key for the three panels, in rows under the title, the words in the curves' colours.
  std::vector<std::pair<std::string, std::string>> keys{{"'measured'", "'#999999'"}};
  for (std::size_t m = 0; m < models; ++m) keys.push_back({plain_text(p.models[m]), series_colour(m)});
  torques += text_key(keys, "1-lh(TL*2+0.6)");
  keys.erase(keys.begin());
  residuals += text_key(keys, "1-lh(TL*2+0.6)");
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string joint = std::to_string(i + 1);
    if (i == 2) {
      torques += "set format x '%g'\nset xlabel 'time {/:Italic t} [s]'\n";
      residuals += "set format x '%g'\nset xlabel 'time {/:Italic t} [s]'\n";
    }
    auto range_tics = [&](std::size_t first, std::size_t step, std::size_t count) {
      double low = INFINITY, high = -INFINITY;
      for (std::size_t k = 0; k < count; ++k) {
        for (const double v : data.columns[first + k * step]) {
          if (std::isfinite(v)) low = std::min(low, v), high = std::max(high, v);
        }
      }
      return fitted_tics("y", low, high, "0.18");
    };
    torques += range_tics(1 + i, 3, models + 1);
    residuals += range_tics(4 + 3 * models + i, 3, models);
    torques += "set ylabel " + gnuplot_string("τ_" + joint) + "\nplot $" + block + " using 1:" + column(1 + i) +
               " title 'measured' with lines linewidth 4 linecolor rgb '#bbbbbb'";
    // Each model's rms on this joint, in the key's order.
    std::string rms_text = "rms:";
    for (std::size_t m = 0; m < models; ++m) rms_text += (m ? " / " : " ") + gnuplot_number(1e3 * rms(p.predicted[m][i], p.tau[i]), "%.3g");
    residuals += "set label 5 " + gnuplot_string(rms_text) + " at graph 0.01, graph 0.88 left front font NOTE textcolor rgb '#555555'\n";
    residuals += "set ylabel " + gnuplot_string("Δτ_" + joint) + "\nplot ";
    for (std::size_t m = 0; m < models; ++m) {
      torques += ", $" + block + " using 1:" + column(4 + 3 * m + i) + " notitle" +
                 " with lines linewidth 1.2 linecolor rgb " + series_colour(m);
      residuals += std::string(m ? ", " : "") + "$" + block + " using 1:" + column(4 + 3 * models + 3 * m + i) +
                   " notitle" +
                   " with lines linewidth 1.2 linecolor rgb " + series_colour(m);
    }
    torques += "\n";
    residuals += "\n";
    if (i == 0) {
      torques += "set key off\n";
      residuals += "set key off\n";
    }
  }
  return {{prefix + "torques", title + "joint torques τ [N·m]", torques, 1.1},
          {prefix + "residuals", title + "residuals Δτ = τ_{model} − τ [mN·m]", residuals, 1.25}};
}

// The three split estimates with their 95 % intervals, against 2/3 (with the tolerance band) and 1/2.
Figure split_figure(const Json& report, const std::string& title) {
  const Json& split = member(report, "rod_split", title);
  const double paper = split.value("paper", 2.0 / 3.0);
  const double tolerance = split.value("tolerance", 0.01);
  const char* keys[] = {"joint", "inertial", "gravity"};
  const char* names[] = {"α (joint)", "α_I", "α_G"};
  double low = std::min(0.5, paper - tolerance), high = std::max(0.5, paper + tolerance);
  std::string rows, labels;
  for (int i = 0; i < 3; ++i) {
    const Json& estimate = member(split, keys[i], title + ": rod_split");
    const std::string verdict = estimate.value("verdict", "not identifiable");
    const bool identifiable = estimate.contains("value") && estimate["value"].is_number() && estimate.contains("ci95") &&
                              estimate["ci95"].is_array() && estimate["ci95"].size() == 2;
    if (!identifiable) {
      labels += "set label " + gnuplot_string("not identifiable") + " at " + std::to_string(i) + ", graph 0.5 center font SMALL\n";
      continue;
    }
    const double value = estimate["value"].get<double>();
    const double a = estimate["ci95"][0].get<double>(), b = estimate["ci95"][1].get<double>();
    low = std::min(low, a);
    high = std::max(high, b);
    rows += std::to_string(i) + " " + gnuplot_number(value, "%.10g") + " " + gnuplot_number(a, "%.10g") + " " + gnuplot_number(b, "%.10g") + "\n";
    const std::string at = " at " + std::to_string(i) + ".08, first " + gnuplot_number(value, "%.10g") + " left font NOTE";
    labels += "set label " + gnuplot_string(gnuplot_number(value, "%.4f") + " ± " + gnuplot_number(0.5 * (b - a), "%.2g")) + at + " offset 0,0.6\n";
    labels += "set label " + plain_text(verdict) + at + " offset 0,-0.6\n";
  }
  const double pad = 0.12 * (high - low);
  std::string s;
  s += "set title TITLE font BIG\n";
  s += "set xrange [-0.5:3.4]\nset yrange [" + gnuplot_number(low - pad) + ":" + gnuplot_number(high + pad) + "]\n";
  s += fitted_tics("y", low - pad, high + pad, "0.6");
  s += "set xtics (";
  for (int i = 0; i < 3; ++i) s += std::string(i ? ", " : "") + gnuplot_string(names[i]) + " " + std::to_string(i);
  s += ")\nset ylabel 'fraction at the arm'\nset grid ytics\n";
  s += "unset key\nset bmargin 8\n" +
       text_key({{gnuplot_string("— the paper's 2/3 (band ±" + gnuplot_number(tolerance) + ")"), series_colour(0)},
                 {"'- - rigid rod, 1/2'", series_colour(1)}, {"'● estimate, 95 %'", "'#000000'"}}, "lh(4.2)", 1);
  s += "set object 1 rect from graph 0, first " + gnuplot_number(paper - tolerance) + " to graph 1, first " +
       gnuplot_number(paper + tolerance) + " behind fillcolor rgb '#dbe9f6' fillstyle solid 1.0 noborder\n";
  s += labels;
  if (!rows.empty()) s += "$split << EOD\n" + rows + "EOD\n";
  s += "plot " + gnuplot_number(paper, "%.10g") + " title " + gnuplot_string("the paper's 2/3 (band ±" + gnuplot_number(tolerance) + ")") +
       " with lines linewidth 2 linecolor rgb '#0072b2', \\\n  0.5 title \"rigid rod's centre of mass, 1/2\" with lines "
       "linewidth 2 dashtype 2 linecolor rgb '#d55e00'";
  if (!rows.empty()) {
    s += ", \\\n  $split using 1:2:3:4 title 'estimate' with yerrorbars pointtype 7 pointsize 1.3 linewidth 2 linecolor rgb '#000000'";
  }
  return {"identify-split", "long-rod mass split α", s + "\n", 1.0};
}

}  // namespace

std::vector<TorquePredictions> report_predictions(const Json& report, const fs::path& report_file) {
  const std::string source = report_file.string();
  const Mechanism mechanism = mechanism_of(report, source);
  LogReadOptions options = read_options_of(report, source);
  if (report.contains("recording") && report["recording"].is_string()) {  // a recording: read through its map again
    options.recording = std::make_shared<const RecordingMap>(
        read_recording_map(locate_file(report["recording"].get<std::string>(), report_file, "the recording map it was read through")));
  }
  const Json& models_json = member(report, "models", source);
  std::vector<ModelFit> models;
  for (const std::string& name : kModelOrder) {
    if (models_json.contains(name)) models.push_back(model_of(models_json, name, source));
  }
  const Json& log = member(report, "log", source);
  if (!log.is_string()) throw InputError(source + ": `log` must be a file name");
  std::vector<TorquePredictions> predictions{predict(locate_log(log.get<std::string>(), report_file), mechanism, options, models)};
  if (report.contains("validation") && report["validation"].is_object()) {
    const Json& other = member(report["validation"], "log", source + ": validation");
    if (!other.is_string()) throw InputError(source + ": validation.log must be a file name");
    predictions.push_back(predict(locate_log(other.get<std::string>(), report_file), mechanism, options, models));
  }
  return predictions;
}

std::vector<Figure> identification_figures(const Json& report, const std::string& report_name,
                                           const std::vector<TorquePredictions>& predictions) {
  // "(config data/identify-rigid.json)" when the report names the mechanism's config.
  std::string configured;
  if (report.contains("mechanism") && report["mechanism"].contains("source") && report["mechanism"]["source"].is_string()) {
    const std::string source = report["mechanism"]["source"].get<std::string>();
    configured = source.rfind("default mechanism", 0) == 0 ? " (default mechanism)" : " (config " + source + ")";
  }
  std::vector<Figure> figures;
  for (std::size_t i = 0; i < predictions.size(); ++i) {
    const std::string prefix = i == 0 ? "identify-" : "validation-";
    for (Figure& figure : torque_figures(predictions[i], prefix, i == 0 ? "" : "validation log: ")) figures.push_back(std::move(figure));
  }
  figures.push_back(split_figure(report, report_name + configured));
  // The figures name what they show; the report and its mechanism are in the corner.
  figures.back().commands = corner_note({report_name + configured}) + figures.back().commands;
  return figures;
}

}  // namespace delta
