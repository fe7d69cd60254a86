// Publication figures: physical sizes and fonts, titles (--title, --no-title), one curve per value
// of a second parameter (--by), heat maps on real axes with a logarithmic colour scale, overlay
// legends that name what differs, and kept scripts that redraw the figure. Checked on the data and
// the commands the figures are drawn from, not on pixels.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/errors.hpp"
#include "delta/io/csv.hpp"
#include "delta/plot/gnuplot.hpp"
#include "delta/plot/plot.hpp"

namespace delta {
namespace {

using namespace delta::test;
using Json = nlohmann::json;

// The rows of data block `$name` in `script`, each as its numbers.
std::vector<std::vector<double>> block_rows(const std::string& script, const std::string& name) {
  std::vector<std::vector<double>> rows;
  const std::size_t start = script.find("$" + name + " << EOD\n");
  if (start == std::string::npos) return rows;
  std::istringstream in(script.substr(start));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line) && line != "EOD") {
    std::istringstream cells(line);
    std::vector<double> row;
    for (std::string cell; cells >> cell;) row.push_back(cell == "NaN" ? NAN : std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

TEST(PublicationSize, PhysicalSizesFontsAndDpiAreReadWithTheirUnits) {
  ImageStyle style;
  parse_image_size("3.5in", style);
  EXPECT_TRUE(style.physical);
  EXPECT_DOUBLE_EQ(style.width, 3.5);
  EXPECT_DOUBLE_EQ(style.height, 0);  // each figure keeps its own shape
  parse_image_size("8.9cm,6.5cm", style);
  EXPECT_NEAR(style.width, 8.9 / 2.54, 1e-12);
  EXPECT_NEAR(style.height, 6.5 / 2.54, 1e-12);
  parse_image_size("7inx2.6in", style);
  EXPECT_DOUBLE_EQ(style.width, 7);
  EXPECT_DOUBLE_EQ(style.height, 2.6);
  parse_image_size("640x480", style);
  EXPECT_FALSE(style.physical);
  EXPECT_DOUBLE_EQ(style.width, 640);
  for (const char* bad : {"3.5", "0.2in", "30in", "3.5in,", "3.5in,2", "3.5pt", "in", "100x50"}) {
    try {
      parse_image_size(bad, style);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find("in or cm"), std::string::npos) << error.what();
    }
  }
  parse_image_font("Latin Modern Roman,9", style);
  EXPECT_EQ(style.font_face, "Latin Modern Roman");
  EXPECT_DOUBLE_EQ(style.font_pt, 9);
  parse_image_font(",8", style);
  EXPECT_EQ(style.font_face, "Latin Modern Roman");
  EXPECT_DOUBLE_EQ(style.font_pt, 8);
  for (const char* bad : {"", ",", "Sans,2", "Sans,x", "Sa'ns"}) EXPECT_THROW(parse_image_font(bad, style), InputError) << bad;
  EXPECT_THROW(parse_image_dpi(20, style), InputError);
  EXPECT_EQ(parse_image_format("eps"), ImageFormat::eps);
}

// A results.csv of a Kp x Kd grid: metric = kp * kd (so every curve and cell is known).
CsvRecords grid_results(const fs::path& dir, bool with_failure) {
  std::string csv = "run,status,controller.kp,controller.kd,rms_m,max_m,settled_rms_m,settled_max_m,wall_time_s,error\n";
  int run_index = 0;
  for (const double kd : {5.0, 10.0}) {
    for (const double kp : {100.0, 1000.0, 10000.0}) {
      const bool failed = with_failure && kp == 10000.0 && kd == 10.0;
      const double m = kp * kd * 1e-6;  // [m]
      char row[256];
      std::snprintf(row, sizeof row, "run-%04d,%s,%g,%g,%g,%g,%g,%s,0.1,\n", run_index++, failed ? "failed" : "ok", kp, kd, m, m, m,
                    failed ? "" : std::to_string(m).c_str());
      csv += row;
    }
  }
  write(dir, "results.csv", csv);
  return read_csv_records(dir / "results.csv");
}

TEST(PublicationSweep, ByDrawsOneCurvePerValueOfTheSecondParameterWithItsKeyAndUnits) {
  const fs::path dir = scratch("publication_by");
  const CsvRecords results = grid_results(dir, true);
  SweepPlotOptions options;
  options.x = "controller.kp";
  options.by = "controller.kd";
  const std::vector<Figure> figures = sweep_figures(results, options);
  ASSERT_EQ(figures.size(), 1u);
  const std::string& s = figures[0].commands;
  // Curve k holds the ok runs of the k-th Kd, sorted by Kp, the metric in mm.
  const auto first = block_rows(s, "ok0"), second = block_rows(s, "ok1");
  ASSERT_EQ(first.size(), 3u);
  ASSERT_EQ(second.size(), 2u);  // Kd = 10, Kp = 10000 failed: marked, not on the curve
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(first[i][0], std::pow(10.0, 2 + i));
    EXPECT_NEAR(first[i][1], first[i][0] * 5 * 1e-3, 1e-9);
  }
  EXPECT_NEAR(second[1][1], 1000 * 10 * 1e-3, 1e-9);
  EXPECT_EQ(block_rows(s, "failed").size(), 1u);
  EXPECT_NE(s.find("title 'K_d'"), std::string::npos) << "the key is titled by the parameter";
  EXPECT_NE(s.find("title '5'"), std::string::npos);
  EXPECT_NE(s.find("title '10'"), std::string::npos);
  EXPECT_NE(s.find("set xlabel 'K_p'"), std::string::npos);
  EXPECT_NE(s.find("set ylabel 'settled max error [mm]'"), std::string::npos);

  // A parameter's symbol and unit come from the config schema.
  options = {};
  write(dir, "mass.csv", "run,status,plant.masses.long_rod,rms_m,error\nrun-0000,ok,0.02,0.001,\nrun-0001,ok,0.03,0.002,\n");
  options.metric = "rms_m";
  const std::string mass = sweep_figures(read_csv_records(dir / "mass.csv"), options)[0].commands;
  EXPECT_NE(mass.find("set xlabel 'm_{lp} [kg]'"), std::string::npos) << mass;

  options = {};
  options.x = "controller.kp";
  options.by = "controller.kp";
  EXPECT_THROW(sweep_figures(results, options), InputError);
  options.by = "controller.kd";
  options.y = "controller.kd";
  EXPECT_THROW(sweep_figures(results, options), InputError);
}

TEST(PublicationSweep, AHeatMapDrawsCellsAtTheirValuesWithLogarithmicColoursWhenAsked) {
  const fs::path dir = scratch("publication_heat");
  const CsvRecords results = grid_results(dir, false);
  SweepPlotOptions options;
  options.log_x = true;
  options.log_c = true;
  const std::string s = sweep_figures(results, options)[0].commands;
  // Cells: x, y, x from..to, y from..to, metric [mm]. On a log axis the edges are the geometric
  // midpoints, the end cells as wide (in log) as their neighbours: 10^1.5, 10^2.5, 10^3.5, 10^4.5.
  const auto cells = block_rows(s, "cells");
  ASSERT_EQ(cells.size(), 6u);
  for (const auto& cell : cells) {
    const double kp = cell[0], kd = cell[1];
    EXPECT_NEAR(cell[2], kp / std::sqrt(10.0), 1e-9 * kp);
    EXPECT_NEAR(cell[3], kp * std::sqrt(10.0), 1e-9 * kp);
    // Kd levels 5 and 10 (linear): edges 2.5, 7.5, 12.5.
    EXPECT_DOUBLE_EQ(cell[4], kd - 2.5);
    EXPECT_DOUBLE_EQ(cell[5], kd + 2.5);
    EXPECT_NEAR(cell[6], kp * kd * 1e-3, 1e-9);
  }
  EXPECT_NE(s.find("set logscale x"), std::string::npos);
  EXPECT_NE(s.find("set logscale cb"), std::string::npos);
  EXPECT_EQ(s.find("set logscale y"), std::string::npos);
}

// Two runs of one config that differ in K_p: the legend names K_p's values, not the file twice.
TEST(PublicationRuns, OverlayLegendsNameTheSettingsThatDiffer) {
  const fs::path dir = scratch("publication_overlay");
  ASSERT_EQ(run("run " + kPaper + " --set duration=0.3 --out " + (dir / "a").string() + " -q", dir).exit_code, 0);
  ASSERT_EQ(run("run " + kPaper + " --set duration=0.3 --set controller.kp=2500 --out " + (dir / "b").string() + " -q", dir).exit_code, 0);
  const std::vector<Figure> figures = run_figures({read_run_log(dir / "a"), read_run_log(dir / "b")});
  const std::string& fig6 = figures[2].commands;
  EXPECT_NE(fig6.find("'controller.kp = 1900' noenhanced"), std::string::npos) << fig6.substr(fig6.find("plot"), 600);
  EXPECT_NE(fig6.find("'controller.kp = 2500' noenhanced"), std::string::npos);
  EXPECT_EQ(fig6.find("paper.json"), std::string::npos) << "no file names in the figure";
  for (const Figure& figure : figures) EXPECT_EQ(figure.title.find(".json"), std::string::npos) << figure.title;
}

TEST(PublicationScript, KeepScriptWritesAScriptAndItsDataThatRedrawTheFigureWithTheTitleAsked) {
  if (find_gnuplot().empty()) GTEST_SKIP() << "no gnuplot";
  const fs::path dir = scratch("publication_keep");
  ASSERT_EQ(run("run " + kPaper + " --set duration=0.4 --out " + (dir / "r").string() + " -q", dir).exit_code, 0);
  const Result kept = run("plot " + (dir / "r").string() + " --out " + (dir / "fig").string() +
                          " --size 3.5in --format pdf --keep-script --title 'Run A' -q", dir);
  ASSERT_EQ(kept.exit_code, 0) << kept.err;
  const std::string script = slurp(dir / "fig/fig4-x-tracking.gp"), data = slurp(dir / "fig/fig4-x-tracking.dat");
  EXPECT_NE(script.find("load 'fig4-x-tracking.dat'"), std::string::npos);
  EXPECT_NE(script.find("set output 'fig4-x-tracking.pdf'"), std::string::npos);
  EXPECT_NE(script.find("TITLE = 'Run A'; TL = 1"), std::string::npos);
  EXPECT_NE(script.find("size 3.5in,2.17in"), std::string::npos) << "3.5 in wide, Fig. 4's own shape";
  // pdfcairo halves fonts unless told: a 9 pt label must be 9 pt on the page.
  EXPECT_NE(script.find("font 'Sans,9' fontscale 1 linewidth 2"), std::string::npos) << script.substr(0, 600);
  EXPECT_EQ(script.find("<< EOD"), std::string::npos) << "the data are in the .dat file";
  // The data are the log's: x [m] of the first row in the block is the log's first x.
  const auto rows = block_rows(data, "run0");
  ASSERT_GT(rows.size(), 300u);
  const CsvRecords log = read_csv_records(dir / "r/log.csv");
  EXPECT_NEAR(rows[0][1], std::stod(log.rows[0][static_cast<std::size_t>(log.find("x"))]), 1e-9);
  // Fig. 7 uses the blocks Fig. 4 defined: its own .dat has them too.
  EXPECT_NE(slurp(dir / "fig/fig7-joint-angles.dat").find("$run0 << EOD"), std::string::npos);
  // gnuplot redraws it from the kept files alone.
  fs::remove(dir / "fig/fig4-x-tracking.pdf");
  ASSERT_EQ(std::system(("cd '" + (dir / "fig").string() + "' && gnuplot fig4-x-tracking.gp 2>/dev/null").c_str()), 0);
  EXPECT_EQ(slurp(dir / "fig/fig4-x-tracking.pdf").rfind("%PDF", 0), 0u);

  const Result untitled = run("plot " + (dir / "r").string() + " --out " + (dir / "plain").string() + " --no-title --keep-script -q", dir);
  ASSERT_EQ(untitled.exit_code, 0) << untitled.err;
  EXPECT_NE(slurp(dir / "plain/fig6-cartesian-errors.gp").find("TITLE = ''; TL = 0"), std::string::npos);
  const Result both = run("plot " + (dir / "r").string() + " --out " + (dir / "x").string() + " --no-title --title T", dir);
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.err.find("--title and --no-title"), std::string::npos) << both.err;
}

TEST(PublicationSize, EveryFigureTypeRendersAtAColumnAndAPageWidthInPdfAndPng) {
  if (find_gnuplot().empty()) GTEST_SKIP() << "no gnuplot";
  const fs::path dir = scratch("publication_sizes");
  ASSERT_EQ(run("run " + kPaper + " --set duration=2.5 --out " + (dir / "r").string() + " -q", dir).exit_code, 0);
  for (const char* size : {"3.5in", "7in"}) {
    for (const char* format : {"pdf", "png"}) {
      const fs::path out = dir / (std::string(size) + format);
      const Result drawn = run("plot " + (dir / "r").string() + " --out " + out.string() + " --size " + size + " --format " + format, dir);
      ASSERT_EQ(drawn.exit_code, 0) << drawn.err;
      EXPECT_EQ(drawn.err, "") << size << " " << format << ": gnuplot warned";
    }
  }
  // A PNG at 3.5 in and 300 dpi is 1050 pixels wide.
  const std::string png = slurp(dir / "3.5inpng/fig4-x-tracking.png");
  ASSERT_GT(png.size(), 24u);
  const auto byte = [&](std::size_t i) { return static_cast<unsigned>(static_cast<unsigned char>(png[i])); };
  EXPECT_EQ((byte(16) << 24) | (byte(17) << 16) | (byte(18) << 8) | byte(19), 1050u);
}

}  // namespace
}  // namespace delta
