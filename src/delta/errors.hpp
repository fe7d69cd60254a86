#pragma once
// Typed errors. Each carries the exit code the CLI returns (docs/model.md §4); only apps/ catches them.
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace delta {

/// Bad usage or bad input (a file, a config value, a CSV line): exit code 2.
/// The message names the place (file, JSON path or CSV line) and what was expected.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Several problems with one input (a config that breaks its schema in more than one place):
/// what() is the first, problems() all of them, each a full line naming the place.
class InputProblems : public InputError {
 public:
  explicit InputProblems(std::vector<std::string> problems)
      : InputError(problems.empty() ? std::string("invalid input") : problems.front()),
        problems_(std::move(problems)) {}
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  std::vector<std::string> problems_;
};

/// The run itself failed (diverged, singular configuration reached, target out of the
/// workspace) after writing what it had: exit code 1.
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The outputs could not be written (disk full, permission denied, an I/O error): exit code 3.
/// The message names the file and the operating system's reason (strerror). The previous
/// outputs are left as they were, unless previous_outputs_unchanged() says otherwise (a set of
/// files of which some were replaced before the failure; the message then says which).
class IoError : public std::runtime_error {
 public:
  explicit IoError(const std::string& what, bool previous_outputs_unchanged = true)
      : std::runtime_error(what), previous_outputs_unchanged_(previous_outputs_unchanged) {}
  bool previous_outputs_unchanged() const { return previous_outputs_unchanged_; }

 private:
  bool previous_outputs_unchanged_ = true;
};

/// Work stopped by SIGINT/SIGTERM (interrupt.hpp) before it wrote its outputs: nothing was written,
/// temporaries are removed, a child process is ended. Exit code 128 + the signal's number.
class Interrupted : public std::runtime_error {
 public:
  Interrupted(int signal_number, const std::string& what) : std::runtime_error(what), signal_(signal_number) {}
  int signal_number() const { return signal_; }

 private:
  int signal_;
};

/// A kinematic query that has no regular answer. Callers translate it into an InputError
/// (a target in the config) or a RunError (a state reached during a run), adding the time.
class KinematicError : public std::runtime_error {
 public:
  enum class Kind { out_of_workspace, serial_singularity, parallel_singularity };
  KinematicError(Kind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

/// User text as a message echoes it: whole when short, else its start and its length (a 100 KB
/// `--set` value is not printed back whole).
inline std::string shown_text(const std::string& text, std::size_t limit = 80) {
  if (text.size() <= limit) return text;
  return text.substr(0, limit) + "... (" + std::to_string(text.size()) + " characters)";
}

inline constexpr int kExitOk = 0;
inline constexpr int kExitRunFailed = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitIoError = 3;
/// A run stopped by a signal exits 128 + the signal's number, as a shell reports it.
inline constexpr int kExitInterruptedBase = 128;

}  // namespace delta
