// Text from files someone else made must never become a command: every route by which a name, a
// label or a file name reaches a gnuplot script or an XML file, with a planted shell command.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/io/escape.hpp"
#include "delta/plot/gnuplot.hpp"

namespace delta {
namespace {

using namespace delta::test;
using Json = nlohmann::json;

// ---- the escaping functions -----------------------------------------------------------------------

// What gnuplot reads back from a single-quoted string: '' is a quote; anything else is itself.
std::string unquote_gnuplot(const std::string& quoted) {
  std::string text;
  for (std::size_t i = 1; i + 1 < quoted.size(); ++i) {
    text += quoted[i];
    if (quoted[i] == '\'') ++i;  // the second of a doubled quote
  }
  return text;
}

TEST(Escaping, EveryByteInAGnuplotStringStaysInsideOneTokenOnOneLine) {
  for (int byte = 0; byte < 256; ++byte) {
    const std::string text = std::string("a") + static_cast<char>(byte) + "b'!c";
    const std::string quoted = gnuplot_string(text);
    ASSERT_EQ(quoted.front(), '\'') << byte;
    ASSERT_EQ(quoted.back(), '\'') << byte;
    for (const char c : quoted) {
      ASSERT_FALSE(static_cast<unsigned char>(c) < 0x20 || c == 0x7f) << "byte " << byte << " left a control character";
    }
    // Between the outer quotes every quote is doubled: the string cannot end early.
    const std::string inner = quoted.substr(1, quoted.size() - 2);
    for (std::size_t i = 0; i < inner.size(); ++i) {
      if (inner[i] == '\'') {
        ASSERT_TRUE(i + 1 < inner.size() && inner[i + 1] == '\'') << "byte " << byte << ": " << quoted;
        ++i;
      }
    }
    EXPECT_EQ(unquote_gnuplot(quoted), visible_text(text)) << byte;
  }
  EXPECT_EQ(gnuplot_string("x\n!touch PWNED\n#"), "'x\\n!touch PWNED\\n#'");
  EXPECT_EQ(gnuplot_string("it's"), "'it''s'");
  EXPECT_EQ(gnuplot_string("\xce\xb8 = 2/3"), "'\xce\xb8 = 2/3'");        // UTF-8 passes
  EXPECT_EQ(gnuplot_string("a\xff" "b"), "'a\xef\xbf\xbd" "b'");          // not UTF-8: U+FFFD
  EXPECT_EQ(gnuplot_string(std::string("a\0b", 3)), "'a\\x00b'");
}

TEST(Escaping, XmlCommentsCannotBeClosedAndAttributesCannotBeLeft) {
  EXPECT_EQ(xml_comment_text("a--b-->c<!-- d -"), "a- -b- ->c<!- - d - ");
  for (const std::string text : {"--", "-->", "x-", "---->", "\n-->\n<evil/>"}) {
    const std::string comment = xml_comment_text(text);
    EXPECT_EQ(comment.find("--"), std::string::npos) << text;
    EXPECT_NE(comment.back(), '-') << text;
  }
  EXPECT_EQ(xml_attribute_value("a\"b'<c>&d\n"), "a&quot;b&apos;&lt;c&gt;&amp;d\\n");
}

TEST(Escaping, AScriptLineThatWouldRunAShellCommandIsCaughtBeforeGnuplotSeesIt) {
  EXPECT_NO_THROW(require_plain_script("set title 'a'\n$d << EOD\n!not a command inside data\nEOD\nplot $d\n"));
  EXPECT_THROW(require_plain_script("set title 'a\n!touch PWNED\n#'\n"), std::logic_error);
  EXPECT_THROW(require_plain_script("set title 'a'\n  !ls\n"), std::logic_error);
  EXPECT_THROW(require_plain_script(std::string("set title 'a\rb'\n")), std::logic_error);
}

TEST(Escaping, FigureNamesAreSafeFileNames) {
  EXPECT_EQ(safe_file_stem("sweep-settled_max"), "sweep-settled_max");
  EXPECT_EQ(safe_file_stem("sweep-../../etc/x"), "sweep-.._.._etc_x");
  EXPECT_EQ(safe_file_stem(".hidden"), "_.hidden");
  EXPECT_EQ(safe_file_stem("a\nb c"), "a_b_c");
  EXPECT_EQ(safe_file_stem(""), "_");
}

// ---- every route through delta-sim plot ------------------------------------------------------------

// A shell command in a name, and the file it would create.
struct Planted {
  fs::path marker;
  std::string text;  // a newline, a shell line, a comment eating the rest; and a quote-breaking variant
  std::string quote_text;
};

// The command names the marker through an environment variable, so that it holds no '/' and fits
// in a file name too.
Planted planted(const fs::path& dir) {
  const fs::path marker = dir / "PWNED";
  setenv("DELTA_TEST_MARKER", marker.c_str(), 1);
  return {marker, "x\n!touch \"$DELTA_TEST_MARKER\"\n#", "x'.system('touch \"$DELTA_TEST_MARKER\"').'"};
}

// A word for /bin/sh that makes `text` (which may hold newlines and quotes) one argument.
std::string shell_word(const std::string& text) {
  std::string format;
  for (const char c : text) {
    if (c == '\n') format += "\\n";
    else if (c == '\'') format += "'\\''";
    else if (c == '\\') format += "\\\\";
    else if (c == '%') format += "%%";
    else format += c;
  }
  return "\"$(printf '" + format + "')\"";
}

// The same run as the shipped example, one second long, into `folder`.
void short_run(const fs::path& folder, const fs::path& dir, const std::string& config = kPaper) {
  const Result result = run("run " + config + " --set duration=0.5" + " --out '" + folder.string() + "' -q", dir);
  ASSERT_EQ(result.exit_code, 0) << result.err;
}

void edit_json(const fs::path& file, const std::function<void(Json&)>& edit) {
  Json document = Json::parse(slurp(file));
  edit(document);
  std::ofstream(file) << document.dump(2);
}

// Plots INPUTS into dir/figs and expects the figures and no marker.
void expect_plot_runs_nothing(const std::string& inputs, const fs::path& dir, const Planted& p, const std::string& what) {
  fs::remove_all(dir / "figs");
  const Result result = run("plot " + inputs + " --out '" + (dir / "figs").string() + "' -q", dir);
  EXPECT_EQ(result.exit_code, 0) << what << ": " << result.err;
  EXPECT_FALSE(fs::exists(p.marker)) << what << ": the planted command ran";
  EXPECT_EQ(result.err.find("internal error"), std::string::npos) << what << ": " << result.err;
  std::error_code error;
  EXPECT_GE(std::distance(fs::directory_iterator(dir / "figs", error), fs::directory_iterator()), 1) << what;
  fs::remove(p.marker);
}

TEST(PlotSecurity, NamesInARunsSummaryNeverRunCommands) {
  const fs::path dir = scratch("plot_security_run");
  const Planted p = planted(dir);
  short_run(dir / "a", dir);
  short_run(dir / "b", dir, (kSourceDir / "data/paper-pd.json").string());
  for (const std::string& text : {p.text, p.quote_text}) {
    for (const char* key : {"config_file", "status"}) {
      fs::copy(dir / "a", dir / "edited", fs::copy_options::recursive | fs::copy_options::overwrite_existing);
      edit_json(dir / "edited/summary.json", [&](Json& s) { s[key] = text; });
      expect_plot_runs_nothing("'" + (dir / "edited").string() + "'", dir, p, std::string("summary ") + key);
      fs::remove_all(dir / "edited");
    }
    // Two runs overlaid name their controllers when they differ.
    fs::copy(dir / "b", dir / "edited", fs::copy_options::recursive);
    edit_json(dir / "edited/summary.json", [&](Json& s) { s["config"]["controller"]["type"] = text; });
    expect_plot_runs_nothing("'" + (dir / "a").string() + "' '" + (dir / "edited").string() + "'", dir, p,
                             "config.controller.type of an overlaid run");
    fs::remove_all(dir / "edited");
  }
  // A folder whose name holds the command (the legend and title name it).
  const fs::path odd = dir / p.text;
  fs::copy(dir / "a", odd, fs::copy_options::recursive);
  fs::remove(odd / "summary.json");  // no summary: the title is the log's path
  expect_plot_runs_nothing(shell_word(odd.string()), dir, p, "a folder name");
  fs::remove_all(odd);
}

TEST(PlotSecurity, AConfigNamedWithACommandIsRunAndPlottedWithoutRunningIt) {
  const fs::path dir = scratch("plot_security_chain");
  const Planted p = planted(dir);
  // delta-sim's own outputs carry the name on: run a config so named, then plot its folder.
  const fs::path config = dir / ("c" + p.text + ".json");
  fs::copy_file(kPaper, config);
  const Result result = run("run " + shell_word(config.string()) + " --set duration=0.5 --out '" + (dir / "r").string() + "' -q", dir);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  expect_plot_runs_nothing("'" + (dir / "r").string() + "'", dir, p, "a config's name, through run's summary");
}

TEST(PlotSecurity, AReportsNamesAndVerdictsNeverRunCommands) {
  const fs::path dir = scratch("plot_security_report");
  const Planted p = planted(dir);
  short_run(dir / "r", dir);
  const Result fitted = run("identify '" + (dir / "r/log.csv").string() + "' --out '" + (dir / "report.json").string() + "' -q", dir);
  ASSERT_EQ(fitted.exit_code, 0) << fitted.err;
  for (const std::string& text : {p.text, p.quote_text}) {
    edit_json(dir / "report.json", [&](Json& r) {
      r["mechanism"]["source"] = text;
      for (auto& [name, split] : r["rod_split"].items()) {
        if (split.is_object()) split["verdict"] = text;
      }
    });
    expect_plot_runs_nothing("'" + (dir / "report.json").string() + "'", dir, p, "mechanism.source and verdicts");
  }
  // The report's own file name is the figures' title.
  fs::copy_file(dir / "report.json", dir / ("rep" + p.text + ".json"));
  expect_plot_runs_nothing(shell_word((dir / ("rep" + p.text + ".json")).string()), dir, p, "a report's file name");
}

TEST(PlotSecurity, ASweepsColumnNamesAndMetricNeverRunCommandsOrLeaveTheFolder) {
  const fs::path dir = scratch("plot_security_sweep");
  const Planted p = planted(dir);
  fs::create_directories(dir / "sweep");
  // results.csv as a sweep writes it, with a parameter and a metric whose names carry the command.
  auto quoted = [](const std::string& text) {
    std::string cell = "\"";
    for (const char c : text) cell += c == '"' ? std::string("\"\"") : std::string(1, c);
    return cell + "\"";
  };
  auto results = [&](const std::string& parameter, const std::string& metric) {
    std::string csv = "run,status," + quoted(parameter) + ",rms,max,settled_rms,settled_max,max_abs_torque_Nm1,"
                      "max_abs_torque_Nm2,max_abs_torque_Nm3,wall_time_s," + quoted(metric) + ",error\n";
    for (int i = 0; i < 4; ++i) {
      csv += "run-000" + std::to_string(i) + ",ok," + std::to_string(1000 + 100 * i) + ",1,2,3,4,5,6,7,0.1," +
             std::to_string(0.5 + i) + ",\n";
    }
    return csv;
  };
  std::ofstream(dir / "sweep/results.csv") << results(p.text, p.text + "m");
  expect_plot_runs_nothing("'" + (dir / "sweep").string() + "' --metric " + shell_word(p.text + "m"), dir, p,
                           "a column name and --metric");
  std::ofstream(dir / "sweep/results.csv") << results(p.quote_text, "rms2");
  expect_plot_runs_nothing("'" + (dir / "sweep").string() + "'", dir, p, "a parameter's name with quotes");
  // A metric that names a path: the figure stays inside --out.
  std::ofstream(dir / "sweep/results.csv") << results("kp", "../../escaped");
  expect_plot_runs_nothing("'" + (dir / "sweep").string() + "' --metric ../../escaped", dir, p, "a metric naming a path");
  EXPECT_TRUE(fs::exists(dir / "figs/sweep-.._.._escaped.png"));
  EXPECT_FALSE(fs::exists(dir / "escaped.png"));
}

// ---- export-mjcf ---------------------------------------------------------------------------------

TEST(MjcfSecurity, AConfigPathWithHyphensOrMarkupStaysInsideTheComment) {
  const fs::path dir = scratch("mjcf_security");
  const fs::path config = dir / "a--b--><evil x=\"1\"><!--.json-";
  fs::copy_file(kPaper, config);
  const Result result = run("export-mjcf '" + config.string() + "' -o '" + (dir / "m.xml").string() + "'", dir);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const std::string xml = slurp(dir / "m.xml");
  const std::size_t open = xml.find("<!--"), close = xml.find("-->");
  ASSERT_NE(open, std::string::npos);
  ASSERT_NE(close, std::string::npos);
  EXPECT_EQ(xml.find("--", open + 4), close) << "a -- inside the comment";
  EXPECT_LT(xml.find("<evil"), close);  // text inside the comment, not an element
  EXPECT_EQ(xml.find("<mujoco"), xml.find('<', close));  // the first element after the comment is ours
}

TEST(MjcfSecurity, ExportRefusesToOverwriteItsOwnConfig) {
  const fs::path dir = scratch("mjcf_self");
  const fs::path config = write(dir, "c.json", slurp(kPaper));
  const Result result = run("export-mjcf '" + config.string() + "' -o '" + config.string() + "'", dir);
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_NE(result.err.find("is also an input"), std::string::npos) << result.err;
  EXPECT_EQ(slurp(config), slurp(kPaper));
}

TEST(MjcfExport, WhatTheFileLeavesOutIsSaidOnStderr) {
  const fs::path dir = scratch("mjcf_left_out");
  const Result plain = run("export-mjcf " + kPaper + " -o '" + (dir / "a.xml").string() + "'", dir);
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_EQ(plain.err.find("leaves out"), std::string::npos) << plain.err;
  const Result r = run("export-mjcf " + kPaper + " --set plant.actuator.coulomb_friction=0.02 --set plant.actuator.torque_limit=1 -o '" +
                           (dir / "b.xml").string() + "'",
                       dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("leaves out plant.actuator.coulomb_friction = 0.02 N*m"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("leaves out plant.actuator.torque_limit = 1 N*m"), std::string::npos) << r.err;
  // The model is still the one the mujoco plant steps: the same file either way.
  EXPECT_EQ(slurp(dir / "a.xml").substr(slurp(dir / "a.xml").find("-->")), slurp(dir / "b.xml").substr(slurp(dir / "b.xml").find("-->")));
}

}  // namespace
}  // namespace delta
