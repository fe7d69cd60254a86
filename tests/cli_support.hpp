#pragma once
// Helpers for the end-to-end tests: scratch folders, running the delta-sim executable (waiting, or
// in the background to signal it), reading files back.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "test_support.hpp"

namespace delta::test {

namespace fs = std::filesystem;
inline const std::string kExe = DELTA_SIM_EXE;
inline const std::string kPaper = (kSourceDir / "data/paper.json").string();

struct Result {
  int exit_code;
  std::string out, err;
};

inline std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

/// The named columns of each data row of a CSV with a header (a log), in the order named.
inline std::vector<std::vector<double>> csv_columns(const fs::path& file, const std::vector<std::string>& names) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::stringstream s(line); std::getline(s, line, ',');) header.push_back(line);
  std::vector<std::size_t> at;
  for (const std::string& name : names) at.push_back(static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin()));
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> v;
    for (std::stringstream s(line); std::getline(s, line, ',');) v.push_back(std::stod(line));
    std::vector<double>& row = rows.emplace_back();
    for (std::size_t c : at) row.push_back(v.at(c));
  }
  return rows;
}

inline fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("delta_sim_cli_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// Runs `delta-sim ARGUMENTS` through the shell, stdout and stderr into files in `dir`.
inline Result run(const std::string& arguments, const fs::path& dir) {
  const std::string command = kExe + " " + arguments + " >" + (dir / "stdout").string() + " 2>" +
                              (dir / "stderr").string();
  const int status = std::system(command.c_str());
  return {WEXITSTATUS(status), slurp(dir / "stdout"), slurp(dir / "stderr")};
}

inline fs::path write(const fs::path& dir, const std::string& name, const std::string& content) {
  std::ofstream(dir / name) << content;
  return dir / name;
}

/// delta-sim started in the background (no shell), output into `dir`/NAME.out and NAME.err.
class Spawned {
 public:
  Spawned(const std::vector<std::string>& arguments, const fs::path& dir, const std::string& name)
      : out_(dir / (name + ".out")), err_(dir / (name + ".err")) {
    std::vector<std::string> all{kExe};
    all.insert(all.end(), arguments.begin(), arguments.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (posix_spawn(&pid_, kExe.c_str(), &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Spawned() {
    if (pid_ > 0 && !waited_) {
      kill(pid_, SIGKILL);
      wait();
    }
  }
  pid_t pid() const { return pid_; }
  void signal(int number) const { kill(pid_, number); }
  /// Waits for the exit; the exit code, or 128 + the signal that killed it.
  Result wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    waited_ = true;
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return {code, slurp(out_), slurp(err_)};
  }

 private:
  fs::path out_, err_;
  pid_t pid_ = -1;
  bool waited_ = false;
};

/// Waits up to `limit` for `condition`, polling; true if it came.
template <class Condition>
bool eventually(Condition condition, std::chrono::milliseconds limit = std::chrono::milliseconds(20000)) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return condition();
}

}  // namespace delta::test
