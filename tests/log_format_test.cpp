// The log's formats: output.format "csv.gz" (the same text, gzip-compressed, that identify and plot
// read as they read log.csv) and output.precision (that many significant digits).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/io/csv.hpp"
#include "delta/errors.hpp"
#include "delta/io/input_files.hpp"
#include "delta/commands/run.hpp"

namespace delta {
namespace {

using namespace delta::test;
using Json = nlohmann::json;

// The text of a file as TextLines reads it (decompressed if gzip), lines joined by '\n'.
std::string text_of(const fs::path& file) {
  std::ifstream in = open_input_file(file);
  TextLines lines(in, file.string());
  std::string line, text;
  while (lines.next(line)) text += line + "\n";
  return text;
}

// Runs the paper's scenario for 3 s into dir/NAME with extra --set arguments.
fs::path run_paper(const fs::path& dir, const std::string& name, const std::string& settings) {
  const Result r = run("run " + kPaper + " -q --set duration=3 " + settings + " --out " + (dir / name).string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return dir / name;
}

TEST(LogFormat, ACompressedLogIsTheSameTextAndIdentifiesToTheSameNumbers) {
  const fs::path dir = scratch("gzip_log");
  const fs::path plain = run_paper(dir, "plain", "");
  const fs::path packed = run_paper(dir, "packed", "--set output.format=csv.gz");
  ASSERT_TRUE(fs::exists(packed / "log.csv.gz"));
  EXPECT_FALSE(fs::exists(packed / "log.csv"));
  // gzip's magic bytes: any gzip tool reads it.
  const std::string bytes = slurp(packed / "log.csv.gz");
  ASSERT_GE(bytes.size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0x1f);
  EXPECT_EQ(static_cast<unsigned char>(bytes[1]), 0x8b);
  EXPECT_LT(bytes.size(), fs::file_size(plain / "log.csv") * 6 / 10);

  const Json summary = Json::parse(slurp(packed / "summary.json"));
  EXPECT_EQ(summary["log"]["file"], "log.csv.gz");
  EXPECT_EQ(summary["log"]["bytes"], bytes.size());
  EXPECT_EQ(summary["log"]["rows"], 3001);
  EXPECT_EQ(log_mismatch(packed, summary), "");
  EXPECT_EQ(text_of(packed / "log.csv.gz"), slurp(plain / "log.csv"));

  // identify: the same report but for the file names. The report goes to log-identify.json.
  for (const fs::path& folder : {plain, packed}) {
    const fs::path log = run_log_in(folder);
    const Result r = run("identify " + log.string() + " -q --from 1", dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    ASSERT_TRUE(fs::exists(folder / "log-identify.json")) << folder;
  }
  const Json a = Json::parse(slurp(plain / "log-identify.json"));
  const Json b = Json::parse(slurp(packed / "log-identify.json"));
  EXPECT_EQ(a["rod_split"], b["rod_split"]);
  EXPECT_EQ(a["models"], b["models"]);
  EXPECT_EQ(a["samples"], b["samples"]);
}

TEST(LogFormat, ChosenColumnsAreTheFullLogsColumnsAndIdentifyTheSame) {
  const fs::path dir = scratch("log_columns");
  const fs::path full = run_paper(dir, "full", "");
  const fs::path lean = run_paper(dir, "lean", "--set output.columns=identify");
  const fs::path picked = run_paper(dir, "picked", "--set 'output.columns=[\"tau2\",\"t\",\"z_d\"]'");
  const CsvRecords all = read_csv_records(full / "log.csv");
  for (const fs::path& folder : {lean, picked}) {
    const CsvRecords part = read_csv_records(folder / "log.csv");
    ASSERT_EQ(part.rows.size(), all.rows.size());
    for (std::size_t c = 0; c < part.header.size(); ++c) {
      const int source = all.find(part.header[c]);
      ASSERT_GE(source, 0) << part.header[c];
      for (std::size_t r = 0; r < part.rows.size(); r += 97) {
        EXPECT_EQ(part.rows[r][c], all.rows[r][static_cast<std::size_t>(source)]) << part.header[c] << " row " << r;
      }
    }
  }
  EXPECT_EQ(read_csv_records(picked / "log.csv").header, (std::vector<std::string>{"tau2", "t", "z_d"}));
  EXPECT_EQ(read_csv_records(lean / "log.csv").header.size(), 13u);
  EXPECT_LT(fs::file_size(lean / "log.csv"), 0.62 * static_cast<double>(fs::file_size(full / "log.csv")));
  // identify reads what it needs from either: the same fit.
  for (const fs::path& folder : {full, lean}) ASSERT_EQ(run("identify " + (folder / "log.csv").string() + " -q --from 1", dir).exit_code, 0);
  const Json a = Json::parse(slurp(full / "log-identify.json"));
  const Json b = Json::parse(slurp(lean / "log-identify.json"));
  EXPECT_EQ(a["rod_split"], b["rod_split"]);
  EXPECT_EQ(a["models"], b["models"]);
}

TEST(LogFormat, ARunsFolderHoldsOneLogWhicheverFormatItWasWrittenIn) {
  const fs::path dir = scratch("switch_format");
  run_paper(dir, "out", "");
  ASSERT_TRUE(fs::exists(dir / "out/log.csv"));
  run_paper(dir, "out", "--set output.format=csv.gz");
  EXPECT_TRUE(fs::exists(dir / "out/log.csv.gz"));
  EXPECT_FALSE(fs::exists(dir / "out/log.csv")) << "the earlier run's log would be taken for this run's";
  EXPECT_EQ(run_log_in(dir / "out"), dir / "out/log.csv.gz");
  // plot finds the compressed log from the folder and from the summary.
  const Result r = run("plot " + (dir / "out").string() + " -q --out " + (dir / "figures").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "figures/fig4-x-tracking.png"));
  run_paper(dir, "out", "");
  EXPECT_TRUE(fs::exists(dir / "out/log.csv"));
  EXPECT_FALSE(fs::exists(dir / "out/log.csv.gz"));
}

TEST(LogFormat, PrecisionGivesThatManySignificantDigitsAndNoMore) {
  const fs::path dir = scratch("precision");
  const fs::path full = run_paper(dir, "full", "");
  const fs::path short_log = run_paper(dir, "six", "--set output.precision=6");
  const std::vector<std::string> columns = {"t", "theta1", "ddtheta3", "tau2", "x", "y_d"};
  const CsvTable a = read_csv(full / "log.csv", columns);
  const CsvTable b = read_csv(short_log / "log.csv", columns);
  ASSERT_EQ(a.rows(), b.rows());
  double worst = 0;
  for (const std::string& column : columns) {
    for (std::size_t row = 0; row < a.rows(); ++row) {
      const double exact = a.column(column)[row], rounded = b.column(column)[row];
      if (exact == 0) {
        EXPECT_EQ(rounded, 0);
        continue;
      }
      worst = std::max(worst, std::abs(rounded - exact) / std::abs(exact));
    }
  }
  EXPECT_LE(worst, 5e-6);  // half a unit in the 6th digit
  EXPECT_GT(worst, 1e-9);  // and it did round
  // No number in the file has more than 6 significant digits.
  std::istringstream text(slurp(short_log / "log.csv"));
  std::string line, field;
  std::getline(text, line);  // the header
  while (std::getline(text, line)) {
    std::istringstream fields(line);
    while (std::getline(fields, field, ',')) {
      const std::string mantissa = field.substr(0, field.find('e'));
      std::string digits;
      for (char c : mantissa) {
        if (c >= '0' && c <= '9') digits += c;
      }
      digits.erase(0, digits.find_first_not_of('0'));
      ASSERT_LE(digits.size(), 6u) << field << " in " << line;
    }
  }
  EXPECT_LT(fs::file_size(short_log / "log.csv"), fs::file_size(full / "log.csv") * 6 / 10);
}

TEST(LogFormat, ConcatenatedGzipMembersReadAsOneFileAndDamageIsBadInput) {
  const fs::path dir = scratch("gzip_members");
  write(dir, "head.csv", "t,theta1\n0,1\n0.5,2\n");
  write(dir, "tail.csv", "1,3\n1.5,4\n");
  const std::string gzip = "gzip -n -c ";
  ASSERT_EQ(std::system((gzip + (dir / "head.csv").string() + " > " + (dir / "both.csv.gz").string() + " && " + gzip +
                         (dir / "tail.csv").string() + " >> " + (dir / "both.csv.gz").string())
                            .c_str()),
            0);
  const CsvTable table = read_csv(dir / "both.csv.gz", {"t", "theta1"});
  ASSERT_EQ(table.rows(), 4u);
  EXPECT_EQ(table.column("theta1")[3], 4.0);
  EXPECT_EQ(table.where(3), (dir / "both.csv.gz").string() + ":5");

  // Cut short inside the second member: an error naming the file, not a shorter table.
  const std::string whole = slurp(dir / "both.csv.gz");
  write(dir, "cut.csv.gz", whole.substr(0, whole.size() - 5));
  try {
    read_csv(dir / "cut.csv.gz", {"t", "theta1"});
    FAIL() << "a truncated gzip file was read";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("cut.csv.gz:"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("gzip"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace delta
