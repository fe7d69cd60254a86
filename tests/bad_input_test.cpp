// The bad-input corpus (tests/bad_inputs/cases.json): each case's exit code, message fragment
// and number of stderr lines, through the real delta-sim executable.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;
const fs::path kCorpus = fs::path(DELTA_SOURCE_DIR) / "tests" / "bad_inputs";

std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void replace_all(std::string& text, const std::string& from, const std::string& to) {
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
}

TEST(BadInputCorpus, EveryCaseGetsItsExitCodeAndMessage) {
  const nlohmann::json manifest = nlohmann::json::parse(slurp(kCorpus / "cases.json"));
  ASSERT_GE(manifest["cases"].size(), 40u);
  const fs::path scratch = fs::temp_directory_path() / "delta_sim_bad_inputs";
  fs::remove_all(scratch);
  fs::create_directories(scratch);
  int index = 0;
  for (const nlohmann::json& c : manifest["cases"]) {
    const std::string name = c["name"];
#ifdef DELTA_HAVE_MUJOCO
    if (c.value("build", "") == "without mujoco") continue;
#else
    if (c.value("build", "") == "with mujoco") continue;
#endif
    const fs::path out = scratch / ("case-" + std::to_string(index++));
    std::string arguments = c["args"];
    replace_all(arguments, "{corpus}", kCorpus.string());
    replace_all(arguments, "{out}", out.string());
    const std::string command = std::string(DELTA_SIM_EXE) + " " + arguments + " >" + (scratch / "stdout").string() +
                                " 2>" + (scratch / "stderr").string();
    const int status = std::system(command.c_str());
    const std::string err = slurp(scratch / "stderr");
    EXPECT_EQ(WEXITSTATUS(status), c["exit"].get<int>()) << name << ": " << err;
    EXPECT_NE(err.find(c["message"].get<std::string>()), std::string::npos) << name << ": got " << err;
    if (c["exit"] == 2) {
      EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), c["lines"].get<long>()) << name << ": " << err;
      EXPECT_FALSE(fs::exists(out)) << name << ": bad input must write nothing";
    } else {
      EXPECT_TRUE(fs::exists(out / "log.csv")) << name << ": a failed run keeps its log";
      EXPECT_TRUE(fs::exists(out / "summary.json")) << name;
    }
  }
}

}  // namespace
