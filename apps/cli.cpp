// What the subcommands share (cli.hpp).
#include "cli.hpp"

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
