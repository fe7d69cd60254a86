// delta-sim plot: decimation keeps what a figure shows; results.csv's quoting; every input kind
// gives its images (format by magic bytes, one file per figure); the errors a user meets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/io/csv.hpp"
#include "delta/errors.hpp"
#include "delta/plot/gnuplot.hpp"
#include "delta/plot/plot.hpp"

namespace delta {
namespace {

using namespace delta::test;
using Json = nlohmann::json;

// ---- decimation ---------------------------------------------------------------------------------

TEST(PlotDecimation, TheEnvelopeKeepsEveryColumnsExtremesAndTheTimeSpan) {
  const std::size_t n = 100001;
  std::vector<double> t(n), smooth(n), spiky(n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = 1e-3 * static_cast<double>(i);
    smooth[i] = std::sin(t[i]);
    spiky[i] = i == 54321 ? 7.0 : i == 777 ? -3.0 : 0.0;  // single-sample spikes a stride would miss
  }
  const PlotData data = decimate_envelope({t, smooth, spiky}, 4000);
  ASSERT_LE(data.rows(), 4000u);
  EXPECT_GE(data.rows(), 3990u);
  EXPECT_TRUE(data.decimated());
  EXPECT_EQ(data.source_rows, n);
  EXPECT_EQ(data.columns[0].front(), t.front());
  EXPECT_EQ(data.columns[0].back(), t.back());
  EXPECT_TRUE(std::is_sorted(data.columns[0].begin(), data.columns[0].end()));
  for (std::size_t c = 1; c < 3; ++c) {
    const auto [low, high] = std::minmax_element(data.columns[c].begin(), data.columns[c].end());
    const auto [true_low, true_high] = std::minmax_element((c == 1 ? smooth : spiky).begin(), (c == 1 ? smooth : spiky).end());
    EXPECT_EQ(*low, *true_low) << "column " << c;
    EXPECT_EQ(*high, *true_high) << "column " << c;
  }
  EXPECT_NE(decimation_note(data).find("4000 points for 100001 samples"), std::string::npos) << decimation_note(data);
}

TEST(PlotDecimation, ShortDataPassUnchangedAndTheStrideKeepsTheLastSample) {
  const std::vector<double> t{0, 1, 2, 3, 4};
  const PlotData same = decimate_envelope({t, t}, 4000);
  EXPECT_FALSE(same.decimated());
  EXPECT_EQ(same.columns[1], t);
  EXPECT_EQ(decimation_note(same), "");

  std::vector<double> many(10001);
  for (std::size_t i = 0; i < many.size(); ++i) many[i] = static_cast<double>(i);
  const PlotData strided = decimate_stride({many, many}, 1000);
  EXPECT_LE(strided.rows(), 1000u);
  EXPECT_EQ(strided.columns[0].front(), 0.0);
  EXPECT_EQ(strided.columns[0].back(), 10000.0);
  EXPECT_EQ(strided.columns[0], strided.columns[1]);  // pairs stay paired
}

TEST(PlotScript, StringsAreQuotedForGnuplot) {
  EXPECT_EQ(gnuplot_string("the paper's 2/3"), "'the paper''s 2/3'");
  std::string script;
  PlotData data;
  data.columns = {{0, 1}, {2.5, NAN}};
  append_data_block(script, "d", data);
  EXPECT_EQ(script, "$d << EOD\n0 2.5\n1 NaN\nEOD\n");
}

TEST(PlotOptions, FormatAndSizeAreCheckedWithTheExpectation) {
  ImageStyle style;
  parse_image_size("640x480", style);
  EXPECT_EQ(style.width, 640);
  EXPECT_EQ(style.height, 480);
  EXPECT_EQ(parse_image_format("svg"), ImageFormat::svg);
  for (const char* bad : {"640", "640x", "x480", "640x480x2", "10x10", "640*480", "-640x480"}) {
    try {
      parse_image_size(bad, style);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find("expected WxH in pixels"), std::string::npos) << error.what();
    }
  }
  EXPECT_THROW(parse_image_format("jpeg"), InputError);
}

// ---- results.csv -------------------------------------------------------------------------------

TEST(CsvRecords, QuotedFieldsHoldCommasQuotesAndLineBreaks) {
  const fs::path dir = scratch("plot_records");
  write(dir, "r.csv", "run,status,controller.kp,error\n"
                      "run-0000,ok,\"[1,2,3]\",\n"
                      "run-0001,failed,5,\"diverged at t = 1 s: \"\"singular\"\"\nsecond line\"\n");
  const CsvRecords records = read_csv_records(dir / "r.csv");
  ASSERT_EQ(records.rows.size(), 2u);
  EXPECT_EQ(records.rows[0][2], "[1,2,3]");
  EXPECT_EQ(records.rows[1][3], "diverged at t = 1 s: \"singular\"\nsecond line");
  EXPECT_EQ(records.lines[1], 3);
  EXPECT_EQ(records.find("status"), 1);

  write(dir, "open.csv", "a,b\n1,\"never closed\n");
  try {
    read_csv_records(dir / "open.csv");
    ADD_FAILURE() << "an unclosed quote was accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("open.csv:2: a quoted field is not closed"), std::string::npos) << error.what();
  }
}

TEST(SweepFigures, UnknownMetricsAndParametersAreNamedWithWhatExists) {
  const fs::path dir = scratch("plot_sweep_errors");
  write(dir, "results.csv",
        "run,status,a,b,c,rms,max,settled_rms,settled_max,max_abs_torque_Nm1,max_abs_torque_Nm2,max_abs_torque_Nm3,wall_time_s,error\n"
        "run-0000,ok,1,2,3,0.1,0.2,0.01,0.02,1,1,1,0.1,\n");
  const CsvRecords results = read_csv_records(dir / "results.csv");
  auto message = [&](const SweepPlotOptions& options) {
    try {
      sweep_figures(results, options);
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("(no error)");
  };
  SweepPlotOptions options;
  EXPECT_NE(message(options).find("3 swept parameters (a, b, c): choose the axes with --x"), std::string::npos) << message(options);
  options.x = "d";
  EXPECT_NE(message(options).find("--x d: not a swept parameter of"), std::string::npos) << message(options);
  EXPECT_NE(message(options).find("(swept: a, b, c)"), std::string::npos) << message(options);
  options.x = "a";
  options.metric = "error";
  EXPECT_NE(message(options).find("--metric error: not a metric"), std::string::npos) << message(options);
  EXPECT_NE(message(options).find("settled_max"), std::string::npos) << message(options);
  options.metric = "settled_rms";
  EXPECT_EQ(sweep_figures(results, options).size(), 1u);
}

// ---- the command, end to end ------------------------------------------------------------------

bool starts_with(const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; }

// The image files of a folder, by name.
std::vector<std::string> images(const fs::path& dir, const std::string& extension) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() == extension) names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

void expect_png_files(const fs::path& dir, const std::vector<std::string>& names) {
  EXPECT_EQ(images(dir, ".png"), names);
  for (const std::string& name : names) {
    const std::string bytes = slurp(dir / name);
    EXPECT_TRUE(starts_with(bytes, "\x89PNG\r\n\x1a\n")) << name;
    EXPECT_GT(bytes.size(), 15000u) << name << ": an image that small has nothing drawn in it";
  }
}

const std::vector<std::string> kRunFigures{"fig4-x-tracking.png", "fig5-yz-path.png", "fig6-cartesian-errors.png",
                                           "fig7-joint-angles.png", "fig8-joint-torques.png"};

TEST(PlotCommand, ARunGivesThePapersFiveFiguresAndItsFolderAndLogGiveTheSameImages) {
  const fs::path dir = scratch("plot_run");
  ASSERT_EQ(run("run " + kPaper + " --set duration=2.5 --out " + (dir / "paper").string() + " -q", dir).exit_code, 0);
  const Result folder = run("plot " + (dir / "paper").string(), dir);
  ASSERT_EQ(folder.exit_code, 0) << folder.err;
  EXPECT_EQ(folder.err, "") << "gnuplot warned: the script has a mistake";
  EXPECT_NE(folder.out.find("5 figures of a run's log"), std::string::npos) << folder.out;
  expect_png_files(dir / "paper", kRunFigures);

  const Result log = run("plot " + (dir / "paper/log.csv").string() + " --out " + (dir / "from-log").string() + " -q", dir);
  ASSERT_EQ(log.exit_code, 0) << log.err;
  EXPECT_EQ(log.out, "");
  for (const std::string& name : kRunFigures) {
    EXPECT_EQ(slurp(dir / "paper" / name), slurp(dir / "from-log" / name)) << name;
  }
}

TEST(PlotCommand, AWallRunAddsTheContactFigureAndAFlatPathDrawsWithoutWarning) {
  const fs::path dir = scratch("plot_wall");
  ASSERT_EQ(run("run " + (kSourceDir / "data/wall.json").string() + " --out " + (dir / "wall").string() + " -q", dir).exit_code, 0);
  const Result r = run("plot " + (dir / "wall").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "") << "gnuplot warned (the y-z path of a push along x is flat)";
  EXPECT_NE(r.out.find("6 figures of a run's log"), std::string::npos) << r.out;
  std::vector<std::string> names = kRunFigures;
  names.push_back("fig9-contact.png");
  expect_png_files(dir / "wall", names);
}

TEST(PlotCommand, SvgAndPdfAreWhatTheyClaimToBe) {
  const fs::path dir = scratch("plot_formats");
  ASSERT_EQ(run("run " + kPaper + " --set duration=0.5 --out " + (dir / "run").string() + " -q", dir).exit_code, 0);
  ASSERT_EQ(run("plot " + (dir / "run").string() + " --format svg --size 640x480 --out " + (dir / "svg").string(), dir).exit_code, 0);
  ASSERT_EQ(run("plot " + (dir / "run").string() + " --format pdf --out " + (dir / "pdf").string(), dir).exit_code, 0);
  ASSERT_EQ(images(dir / "svg", ".svg").size(), 5u);
  ASSERT_EQ(images(dir / "pdf", ".pdf").size(), 5u);
  const std::string svg = slurp(dir / "svg/fig6-cartesian-errors.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("width=\"640\""), std::string::npos);
  EXPECT_TRUE(starts_with(slurp(dir / "pdf/fig8-joint-torques.pdf"), "%PDF"));
}

TEST(PlotCommand, SeveralRunsOverlayIntoOneSetOfFiguresGivenAFolder) {
  const fs::path dir = scratch("plot_overlay");
  ASSERT_EQ(run("run " + kPaper + " --set duration=0.5 --out " + (dir / "ct").string() + " -q", dir).exit_code, 0);
  ASSERT_EQ(run("run " + (kSourceDir / "data/paper-pd.json").string() + " --set duration=0.5 --out " + (dir / "pd").string() + " -q", dir).exit_code, 0);
  const std::string both = (dir / "ct").string() + " " + (dir / "pd/summary.json").string();
  const Result no_out = run("plot " + both, dir);
  EXPECT_EQ(no_out.exit_code, 2);
  EXPECT_NE(no_out.err.find("2 inputs are drawn on the same axes into one set of figures: give --out DIR"), std::string::npos) << no_out.err;
  const Result overlaid = run("plot " + both + " --out " + (dir / "compare").string(), dir);
  ASSERT_EQ(overlaid.exit_code, 0) << overlaid.err;
  EXPECT_EQ(overlaid.err, "");
  expect_png_files(dir / "compare", kRunFigures);
  EXPECT_NE(slurp(dir / "compare/fig6-cartesian-errors.png"), slurp(dir / "ct/log.csv"));
}

TEST(PlotCommand, ALogWithoutAColumnNamesIt) {
  const fs::path dir = scratch("plot_missing_column");
  ASSERT_EQ(run("run " + kPaper + " --set duration=0.1 --out " + (dir / "run").string() + " -q", dir).exit_code, 0);
  // Drop tau2 from every line.
  std::istringstream in(slurp(dir / "run/log.csv"));
  std::string cut;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> fields;
    std::stringstream row(line);
    for (std::string field; std::getline(row, field, ',');) fields.push_back(field);
    fields.erase(fields.begin() + 11);  // t, theta1..3, dtheta1..3, ddtheta1..3, tau1, [tau2]
    for (std::size_t i = 0; i < fields.size(); ++i) cut += (i ? "," : "") + fields[i];
    cut += "\n";
  }
  write(dir, "cut.csv", cut);
  const Result result = run("plot " + (dir / "cut.csv").string(), dir);
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("cut.csv:1: missing column(s) tau2 in the header"), std::string::npos) << result.err;
  EXPECT_TRUE(images(dir, ".png").empty());
}

TEST(PlotCommand, WithoutGnuplotOneLineNamesThePackage) {
  const fs::path dir = scratch("plot_no_gnuplot");
  ASSERT_EQ(run("run " + kPaper + " --set duration=0.1 --out " + (dir / "run").string() + " -q", dir).exit_code, 0);
  const std::string command = "PATH=" + dir.string() + " " + kExe + " plot " + (dir / "run").string() + " 2>" +
                              (dir / "stderr").string();
  const int status = std::system(command.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_EQ(slurp(dir / "stderr"),
            "delta-sim: gnuplot not found on PATH: delta-sim plot draws with gnuplot; install it (Debian: apt-get install "
            "gnuplot-nox)\n");
  EXPECT_TRUE(images(dir / "run", ".png").empty());
}

TEST(PlotCommand, AnIdentificationReportGivesTorquesResidualsAndSplitsForItsLogs) {
  const fs::path dir = scratch("plot_identify");
  const std::string config = (kSourceDir / "data/identify-rigid.json").string();
  ASSERT_EQ(run("run " + config + " --set duration=2 --out " + (dir / "fit").string() + " -q", dir).exit_code, 0);
  ASSERT_EQ(run("run " + (kSourceDir / "data/identify-rigid-validate.json").string() + " --set duration=2 --out " +
                    (dir / "check").string() + " -q", dir).exit_code, 0);
  const Result identified = run("identify " + (dir / "fit/log.csv").string() + " --config " + config + " --validate " +
                                    (dir / "check/log.csv").string() + " --from 0.5 --out " + (dir / "fit/report.json").string() + " -q",
                                dir);
  ASSERT_EQ(identified.exit_code, 0) << identified.err;
  const Json report = Json::parse(slurp(dir / "fit/report.json"));
  EXPECT_EQ(report["requested_window"], Json::parse("[0.5, null]"));
  EXPECT_EQ(report["mechanism"]["geometry"]["arm_angles_deg"].size(), 3u);

  // The logs are re-read as identify read them: each model's residual rms is the report's.
  const std::vector<TorquePredictions> predictions = report_predictions(report, dir / "fit/report.json");
  ASSERT_EQ(predictions.size(), 2u);
  for (std::size_t log = 0; log < 2; ++log) {
    const Json& models = log == 0 ? report["models"] : report["validation"]["models"];
    ASSERT_EQ(predictions[log].models.size(), 5u);
    EXPECT_EQ(static_cast<long>(predictions[log].t.size()), log == 0 ? report["samples"].get<long>() : report["validation"]["samples"].get<long>());
    for (std::size_t m = 0; m < 5; ++m) {
      for (std::size_t j = 0; j < 3; ++j) {
        double sum = 0;
        const auto& predicted = predictions[log].predicted[m][j];
        for (std::size_t k = 0; k < predicted.size(); ++k) sum += std::pow(predicted[k] - predictions[log].tau[j][k], 2);
        const double rms = std::sqrt(sum / static_cast<double>(predicted.size()));
        const double expected = models[predictions[log].models[m]]["torque_rms_Nm"][j].get<double>();
        EXPECT_NEAR(rms, expected, 1e-9 * std::max(expected, 1e-3)) << "log " << log << ", " << predictions[log].models[m] << ", joint " << j;
      }
    }
  }

  const Result plotted = run("plot " + (dir / "fit/report.json").string(), dir);
  ASSERT_EQ(plotted.exit_code, 0) << plotted.err;
  EXPECT_EQ(plotted.err, "");
  expect_png_files(dir / "fit", {"identify-residuals.png", "identify-split.png", "identify-torques.png",
                                 "validation-residuals.png", "validation-torques.png"});

  // Moved with its logs, the report still finds them beside it.
  fs::create_directories(dir / "moved");
  fs::copy_file(dir / "fit/report.json", dir / "moved/report.json");
  Json moved = report;
  moved["log"] = "/nowhere/log.csv";
  moved.erase("validation");
  write(dir / "moved", "report.json", moved.dump());
  const Result missing = run("plot " + (dir / "moved/report.json").string(), dir);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("the log it was fitted on, /nowhere/log.csv, is not there"), std::string::npos) << missing.err;
  fs::copy_file(dir / "fit/log.csv", dir / "moved/log.csv");
  const Result found = run("plot " + (dir / "moved/report.json").string() + " -q", dir);
  ASSERT_EQ(found.exit_code, 0) << found.err;
  expect_png_files(dir / "moved", {"identify-residuals.png", "identify-split.png", "identify-torques.png"});
}

TEST(PlotCommand, ASweepGivesAHeatMapOfTwoParametersAndALineOfOneWithFailuresMarked) {
  const fs::path dir = scratch("plot_sweep");
  const Json grid = {{"base", {{"duration", 0.3}, {"metrics", {{"settle_time", 0.2}}}}},
                     {"parameters", {{"controller.kp", {1000, 1900, 3000}}, {"controller.kd", {5, 10}}}}};
  write(dir, "grid.json", grid.dump());
  ASSERT_EQ(run("sweep " + (dir / "grid.json").string() + " --out " + (dir / "grid").string() + " -q", dir).exit_code, 0);
  const Result heat = run("plot " + (dir / "grid").string() + " --metric max", dir);
  ASSERT_EQ(heat.exit_code, 0) << heat.err;
  EXPECT_EQ(heat.err, "");
  expect_png_files(dir / "grid", {"sweep-max.png"});

  // kp = 1e7 at a 1 ms period diverges: a failed run, marked in the figure.
  const Json line = {{"base", {{"duration", 0.3}, {"metrics", {{"settle_time", 0.2}}}}},
                     {"parameters", {{"controller.kp", {500, 1900, 1e7}}}}};
  write(dir, "line.json", line.dump());
  ASSERT_EQ(run("sweep " + (dir / "line.json").string() + " --out " + (dir / "line").string() + " -q", dir).exit_code, 0);
  ASSERT_NE(slurp(dir / "line/results.csv").find(",failed,"), std::string::npos);
  const Result drawn = run("plot " + (dir / "line/results.csv").string() + " --log xy", dir);
  ASSERT_EQ(drawn.exit_code, 0) << drawn.err;
  EXPECT_EQ(drawn.err, "");
  expect_png_files(dir / "line", {"sweep-settled_max_m.png"});

  const Result bad = run("plot " + (dir / "line").string() + " --metric settled", dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--metric settled: not a metric of"), std::string::npos) << bad.err;
}

TEST(PlotCommand, InputsThatAreNoneOfTheKindsAreRefused) {
  const fs::path dir = scratch("plot_refused");
  fs::create_directories(dir / "empty");
  write(dir, "other.json", "{\"a\": 1}");
  const Result folder = run("plot " + (dir / "empty").string(), dir);
  EXPECT_EQ(folder.exit_code, 2);
  EXPECT_NE(folder.err.find("a folder with no log.csv or log.csv.gz (a run), results.csv (a sweep), workspace.csv (a workspace map) or transparency.csv (a transparency measurement)"), std::string::npos) << folder.err;
  const Result json = run("plot " + (dir / "other.json").string(), dir);
  EXPECT_EQ(json.exit_code, 2);
  EXPECT_NE(json.err.find("expected an identification report (identify --out) or a run's summary.json"), std::string::npos) << json.err;
  const Result format = run("plot " + (dir / "other.json").string() + " --format jpeg", dir);
  EXPECT_EQ(format.exit_code, 2);
  EXPECT_NE(format.err.find("--format jpeg: expected png, svg, pdf or eps"), std::string::npos) << format.err;
}

}  // namespace
}  // namespace delta
