// What the subcommands share (cli.hpp).
#include "cli.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <new>

#include "delta/errors.hpp"
#include "delta/io/escape.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/io/schemas.hpp"

namespace cli {

namespace {

// Numbers on the command line: finite, and positive where the option says so. CLI11's own range
// checks print the whole double range; these say what is expected in a few words.
double option_number(const std::string& text, bool& ok) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  ok = !text.empty() && end != nullptr && *end == '\0';
  return value;
}

// A number that passes `accept`, else "<expectation>, got VALUE".
CLI::Validator number_check(bool (*accept)(double), const char* expectation, const char* name) {
  return CLI::Validator(
      [accept, expectation](const std::string& value) {
        bool ok = false;
        const double number = option_number(value, ok);
        if (!ok) return std::string("expected a number, got ") + delta::shown_text(value, 40);
        return accept(number) ? std::string() : std::string(expectation) + ", got " + value;
      },
      "NUMBER", name);
}

}  // namespace

// An output path given as "" is a slip (an unset shell variable), not the working folder.
const CLI::Validator kNotEmpty(
    [](const std::string& value) { return value.empty() ? std::string("expected a folder name, got an empty string") : std::string(); },
    "", "not empty");
const CLI::Validator kNotEmptyFile(
    [](const std::string& value) { return value.empty() ? std::string("expected a file name, got an empty string") : std::string(); },
    "", "not empty");

const CLI::Validator kFinite = number_check([](double x) { return std::isfinite(x); }, "expected a finite number", "finite");
const CLI::Validator kPositive =
    number_check([](double x) { return std::isfinite(x) && x > 0; }, "must be a positive finite number", "positive");
const CLI::Validator kNonNegative =
    number_check([](double x) { return std::isfinite(x) && x >= 0; }, "must be a finite number >= 0", "non-negative");

CLI::Validator folder_not_stream(const std::string& what_is_written) {
  return CLI::Validator(
      [what_is_written](const std::string& value) {
        return value == "-" ? "`-` would be standard output, but this writes " + what_is_written +
                                  " into a folder, not one stream; give a folder name (./- for a folder called -)"
                            : std::string();
      },
      "", "not -");
}

CLI::Validator file_not_stream(const std::string& why) {
  return CLI::Validator(
      [why](const std::string& value) { return value == "-" ? "`-` (standard input) is not accepted here: " + why : std::string(); },
      "", "not -");
}

void print_warnings(const std::vector<std::string>& warnings) {
  for (const std::string& warning : warnings) std::cerr << "delta-sim: warning: " << delta::visible_text(warning) << "\n";
}

std::string input_stem(const std::string& file) { return file == "-" ? "stdin" : std::filesystem::path(file).stem().string(); }

// A whole number >= 1 (--jobs).
const CLI::Validator kPositiveWhole(
    [](const std::string& value) {
      char* end = nullptr;
      errno = 0;
      const long number = std::strtol(value.c_str(), &end, 10);
      if (!value.empty() && *end == '\0' && errno == 0 && number >= 1) return std::string();
      return "must be a positive whole number, got " + delta::shown_text(value, 40);
    },
    "INT", "whole number");

// "0.341 s", "20 s", "600 s (10 min)", "3600 s (1 h 0 min)": readable at a glance.
std::string duration_text(double seconds) {
  char text[64];
  if (seconds < 100) {
    std::snprintf(text, sizeof text, "%.3g s", seconds);
  } else if (seconds < 3600) {
    std::snprintf(text, sizeof text, "%.0f s (%d min %d s)", seconds, static_cast<int>(seconds / 60),
                  static_cast<int>(std::fmod(seconds, 60)));
  } else {
    std::snprintf(text, sizeof text, "%.0f s (%d h %d min)", seconds, static_cast<int>(seconds / 3600),
                  static_cast<int>(std::fmod(seconds, 3600) / 60));
  }
  return text;
}

// "925x real time", "2.3x real time", "0.45x real time (slower than real time)".
std::string speed_text(double ratio) {
  char text[64];
  if (ratio >= 10) {
    std::snprintf(text, sizeof text, "%.0fx real time", ratio);
  } else if (ratio >= 1) {
    std::snprintf(text, sizeof text, "%.1fx real time", ratio);
  } else {
    std::snprintf(text, sizeof text, "%.2gx real time, slower than real time", ratio);
  }
  return text;
}

std::string millimetres(double metres) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g mm", 1e3 * metres);
  return text;
}

namespace {

std::vector<std::string> subcommand_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(sub->get_name());
  return names;
}

std::string joined(const std::vector<std::string>& words) {
  std::string text;
  for (const std::string& word : words) text += (text.empty() ? "" : ", ") + word;
  return text;
}

}  // namespace

std::optional<int> answer_help_or_unknown_subcommand(CLI::App& app, int argc, char** argv) {
  if (argc < 2) return std::nullopt;
  const std::string first = argv[1];
  const std::vector<std::string> names = subcommand_names(app);
  const bool known = std::find(names.begin(), names.end(), first) != names.end();
  if (first == "help") {
    if (argc == 2) {
      std::cout << app.help();
      return delta::kExitOk;
    }
    const std::string topic = argv[2];
    if (topic == "keys") {  // every config key, for --set (and its bash completion)
      for (const auto& [key, description] : delta::schema_keys(delta::SchemaId::config)) {
        std::cout << key << (key.size() < 40 ? std::string(40 - key.size(), ' ') : std::string("  ")) << description << "\n";
      }
      return delta::kExitOk;
    }
    if (std::find(names.begin(), names.end(), topic) != names.end()) {
      std::cout << app.get_subcommand(topic)->help(app.get_name());
      return delta::kExitOk;
    }
    const std::string near = delta::nearest_word(topic, names);
    std::cerr << "delta-sim: help: `" << delta::visible_text(delta::shown_text(topic, 40)) << "` is not a subcommand"
              << (near.empty() ? std::string() : " (did you mean `" + near + "`?)") << "; the subcommands are "
              << joined(names) << ", or keys (every config key)\n";
    return delta::kExitBadInput;
  }
  if (known || first.empty() || first[0] == '-') return std::nullopt;
  std::string hint;
  if (first == "version") {
    hint = " (did you mean `delta-sim --version`?)";
  } else if (const std::string near = delta::nearest_word(first, names); !near.empty()) {
    hint = " (did you mean `delta-sim " + near + "`?)";
  }
  std::cerr << "delta-sim: `" << delta::visible_text(delta::shown_text(first, 40)) << "` is not a subcommand" << hint
            << "; the subcommands are " << joined(names) << " (see delta-sim help SUBCOMMAND)\n";
  return delta::kExitBadInput;
}

std::string unknown_option_hints(const CLI::App& subcommand, int argc, char** argv) {
  std::vector<std::string> known;
  for (const CLI::Option* option : subcommand.get_options()) {
    for (const std::string& name : option->get_lnames()) known.push_back("--" + name);
  }
  std::string hints;
  for (int i = 1; i < argc; ++i) {
    std::string word = argv[i];
    if (word == "--") break;  // what follows is an argument, not an option
    if (word.rfind("--", 0) != 0 || word.size() == 2) continue;
    word = word.substr(0, word.find('='));
    if (std::find(known.begin(), known.end(), word) != known.end()) continue;
    const std::string near = delta::nearest_word(word, known);
    hints += subcommand.get_name() + ": unknown option " + delta::visible_text(delta::shown_text(word, 40)) +
             (near.empty() ? std::string(" (its options: delta-sim " + subcommand.get_name() + " --help)")
                           : " (did you mean " + near + "?)") + "\n";
  }
  return hints;
}

int report_failure(const std::exception_ptr& failure) {
  try {
    std::rethrow_exception(failure);
  } catch (const delta::InputProblems& error) {
    for (const std::string& problem : error.problems()) std::cerr << "delta-sim: " << delta::visible_text(problem) << "\n";
    return delta::kExitBadInput;
  } catch (const delta::InputError& error) {
    std::cerr << "delta-sim: " << delta::visible_text(error.what()) << "\n";
    return delta::kExitBadInput;
  } catch (const delta::IoError& error) {
    std::cerr << "delta-sim: " << delta::visible_text(error.what()) << (error.previous_outputs_unchanged() ? " (the previous outputs are unchanged)" : "") << "\n";
    return delta::kExitIoError;
  } catch (const delta::Interrupted& error) {
    std::cerr << "delta-sim: " << delta::visible_text(error.what()) << "\n";
    return delta::kExitInterruptedBase + error.signal_number();
  } catch (const std::filesystem::filesystem_error& error) {
    // A file-system call the code did not wrap: still the outputs' problem, with its path and reason.
    std::cerr << "delta-sim: " << delta::visible_text(error.path1().string()) << ": " << error.code().message() << "\n";
    return delta::kExitIoError;
  } catch (const std::bad_alloc&) {
    std::cerr << "delta-sim: out of memory: an input asks for more than this machine has (nothing more was written)\n";
    return delta::kExitRunFailed;
  } catch (const delta::RunError& error) {
    std::cerr << "delta-sim: " << delta::visible_text(error.what()) << "\n";
    return delta::kExitRunFailed;
  } catch (const std::exception& error) {
    std::cerr << "delta-sim: internal error: " << delta::visible_text(error.what()) << "\n";
    return delta::kExitRunFailed;
  } catch (...) {
    std::cerr << "delta-sim: internal error: an exception of an unknown type\n";
    return delta::kExitRunFailed;
  }
}

}  // namespace cli
