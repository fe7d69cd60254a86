// libFuzzer harness: arbitrary bytes in every field that reaches a gnuplot script or an MJCF file
// (a run's config name, status, controller and file name; a report's name, mechanism source,
// verdicts, model and log names; a sweep's column names, cells and --metric; the config path in
// the MJCF comment). Each script must stay one statement per line: no string left open at the end
// of a line, no line that is not a statement this code writes (a planted `!cmd` would be one), and
// figure names must be safe file names. The XML comment must not close early.
//   bash scripts/fuzz.sh 600 writers
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "delta/errors.hpp"
#include "delta/plot/gnuplot.hpp"
#include "delta/mujoco/mujoco_model.hpp"
#include "delta/plot/plot.hpp"

namespace {

[[noreturn]] void fail(const std::string& what, const std::string& script) {
  std::fprintf(stderr, "fuzz_writers: %s\n--- script ---\n%s\n", what.c_str(), script.c_str());
  std::abort();
}

// Every line outside data blocks starts with a statement this code writes and closes every string
// it opens (gnuplot: '...' with '' for a quote, "..." with backslash escapes).
void check_script(const std::string& script) {
  try {
    delta::require_plain_script(script);
  } catch (const std::logic_error& error) {
    fail(error.what(), script);
  }
  std::istringstream in(script);
  bool in_block = false, continued = false;
  for (std::string line; std::getline(in, line);) {
    if (in_block) {
      in_block = line != "EOD";
      continue;
    }
    const std::size_t first = line.find_first_not_of(' ');
    if (first == std::string::npos) continue;
    const std::string start = line.substr(first);
    static const char* statements[] = {"set ", "unset ", "plot ", "reset", "$"};
    bool known = continued;  // the rest of a statement continued with a backslash
    for (const char* statement : statements) known = known || start.rfind(statement, 0) == 0;
    if (!known) fail("a line that is not a statement: " + line, script);
    continued = line.back() == '\\';
    if (line.size() > 6 && line.compare(line.size() - 6, 6, "<< EOD") == 0) in_block = true;
    char open = 0;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (open == '\'') {
        if (c == '\'' && i + 1 < line.size() && line[i + 1] == '\'') ++i;
        else if (c == '\'') open = 0;
      } else if (open == '"') {
        if (c == '\\') ++i;
        else if (c == '"') open = 0;
      } else if (c == '\'' || c == '"') {
        open = c;
      } else if (c == '#') {
        break;  // a comment to the end of the line
      }
    }
    if (open) fail("a string left open at the end of a line: " + line, script);
  }
}

void check_figures(const std::vector<delta::Figure>& figures) {
  for (const delta::Figure& figure : figures) {
    check_script(figure.commands);
    const std::string stem = delta::safe_file_stem(figure.name);
    if (stem.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_+.") != std::string::npos ||
        stem.front() == '.' || stem.find('/') != std::string::npos) {
      fail("an unsafe file name " + stem, figure.commands);
    }
  }
}

delta::PlotData columns_of(std::size_t columns, std::size_t rows) {
  delta::PlotData data;
  data.source_rows = rows;
  data.columns.assign(columns, std::vector<double>(rows));
  for (std::size_t c = 0; c < columns; ++c) {
    for (std::size_t r = 0; r < rows; ++r) data.columns[c][r] = static_cast<double>(r) + 0.1 * static_cast<double>(c);
  }
  return data;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Fields separated by 0x01 (any byte, newline and NUL included, may be in a field).
  std::vector<std::string> field(1);
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] == 0x01 && field.size() < 12) field.emplace_back();
    else field.back() += static_cast<char>(data[i]);
  }
  field.resize(12);

  // The quoting function itself: one token, every quote doubled, no control character.
  const std::string quoted = delta::gnuplot_string(field[0]);
  check_script("set title " + quoted + "\n");

  // Runs: two overlaid, names and statuses from the fuzz.
  std::vector<delta::RunLog> runs(2);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    delta::RunLog& run = runs[i];
    run.file = field[1 + i] + "/log.csv";
    run.config_name = field[3 + i];
    run.status = field[5];
    run.controller = field[6 + i];
    run.rows = 4;
    run.last_t_s = 3;
    run.span_y_m = run.span_z_m = 0.1;
    run.data = columns_of(20, 4);
    run.path = columns_of(4, 4);
    if (i == 1) run.contact = columns_of(5, 4);
  }
  try {
    check_figures(delta::run_figures(runs));
  } catch (const delta::InputError&) {
  }

  // An identification report.
  nlohmann::json report = {{"mechanism", {{"source", field[1]}}},
                           {"rod_split",
                            {{"joint", {{"value", 0.66}, {"ci95", {0.6, 0.7}}, {"verdict", field[2]}}},
                             {"inertial", {{"value", 0.6}, {"ci95", {0.5, 0.7}}, {"verdict", field[3]}}},
                             {"gravity", {{"verdict", "not identifiable"}, {"value", nullptr}}}}},
                           {"split_tolerance", 0.01}};
  delta::TorquePredictions predictions;
  predictions.log = field[4];
  predictions.t = {0, 1, 2, 3};
  predictions.tau.assign(3, {0.1, 0.2, 0.3, 0.4});
  predictions.models = {field[5], field[6]};
  predictions.predicted.assign(2, std::vector<std::vector<double>>(3, {0.1, 0.2, 0.3, 0.5}));
  try {
    check_figures(delta::identification_figures(report, field[7], {predictions, predictions}));
  } catch (const delta::InputError&) {
  } catch (const nlohmann::json::exception&) {
  }

  // A sweep's results.csv with fuzzed column names and cells, and --metric.
  delta::CsvRecords results;
  results.source = "results.csv";
  results.header = {"run", "status", field[8], field[9], "rms", "max", "settled_rms", "settled_max", "max_abs_torque_Nm1",
                    "max_abs_torque_Nm2", "max_abs_torque_Nm3", "wall_time_s", field[10], "error"};
  for (int r = 0; r < 4; ++r) {
    results.rows.push_back({"run-000" + std::to_string(r), r == 3 ? field[11] : "ok", r % 2 ? field[11] : std::to_string(r),
                            std::to_string(r / 2), "1", "2", "3", "4", "5", "6", "7", "0.1", std::to_string(r), ""});
    results.lines.push_back(r + 2);
  }
  for (const std::string& metric : {field[10], std::string("rms")}) {
    delta::SweepPlotOptions options;
    options.metric = metric;
    try {
      check_figures(delta::sweep_figures(results, options));
    } catch (const delta::InputError&) {
    }
  }

  // The MJCF comment: one comment, closed where it should be.
  delta::MujocoMechanism mechanism;
  mechanism.geometry = delta::make_geometry(delta::GeometryParameters{});
  const std::string xml = delta::make_mjcf(mechanism, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), field[0]);
  const std::size_t open = xml.find("<!--"), close = xml.find("-->");
  if (open != 0 || close == std::string::npos || xml.find("--", open + 4) != close || xml.find("<mujoco", close) != xml.find('<', close)) {
    fail("an MJCF comment that closes early or holds --", xml.substr(0, 400));
  }
  return 0;
}
