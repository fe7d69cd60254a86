#pragma once
// Reads a JSON object key by key, checking type and range, recording the value used (given
// or default) into a "resolved" document, and rejecting keys nobody asked for with the nearest
// known key. A null value means "not given" (so `--set key=null` removes a key). Every error is an InputError "SOURCE: PATH = VALUE: expectation".
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "delta/number_text.hpp"

namespace delta {

/// Closed or open interval a number must fall in.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;

  static Range any() { return {}; }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  /// Empty when x is inside, else the rule it breaks ("must be > 0").
  std::string violation(double x) const;
};

/// Three numbers as a JSON array (summaries and reports).
inline nlohmann::json vector_json(const Eigen::Vector3d& v) { return {v[0], v[1], v[2]}; }

/// A JSON value as messages print it (compact, cut at 60 characters, invalid UTF-8 replaced).
std::string describe_json_value(const nlohmann::json& value);
/// "a string", "a number", ... for "expected X, got Y" messages.
const char* json_type_name(const nlohmann::json& value);

/// Edit distance, for "did you mean" suggestions.
std::size_t edit_distance(const std::string& a, const std::string& b);
/// The candidate closest to `word` if it is close enough to be a likely typo, else empty. A
/// candidate naming the same quantity with a unit (`theta` → `theta_deg`, `theta_rad` →
/// `theta_deg`) comes before any that is merely fewer letters away.
std::string nearest_word(const std::string& word, const std::vector<std::string>& candidates);

class JsonReader {
 public:
  /// `node` must outlive the reader; `resolved` receives the values used.
  JsonReader(const nlohmann::json& node, std::string path, std::string source,
             nlohmann::json& resolved);

  bool has(const std::string& key) const;
  const std::string& path() const { return path_; }
  const std::string& source() const { return source_; }

  double number(const std::string& key, double fallback, const Range& range = Range::any());
  double required_number(const std::string& key, const Range& range = Range::any());
  std::optional<double> optional_number(const std::string& key, const Range& range = Range::any());
  long integer(const std::string& key, long fallback, const Range& range = Range::any());
  bool boolean(const std::string& key, bool fallback);
  std::string text(const std::string& key, const std::string& fallback,
                   const std::vector<std::string>& choices = {});
  std::optional<std::string> optional_text(const std::string& key);
  /// Three numbers; with `allow_scalar` a single number stands for all three.
  Eigen::Vector3d vector3(const std::string& key, const Eigen::Vector3d& fallback,
                          const Range& range = Range::any(), bool allow_scalar = false);
  Eigen::Vector3d required_vector3(const std::string& key, const Range& range = Range::any());
  /// A list of numbers of any length (at least `min_size`).
  std::vector<double> numbers(const std::string& key, const Range& range, std::size_t min_size);
  /// A list of exactly `fallback.size()` numbers; `fallback` when absent (recorded as used).
  std::vector<double> numbers(const std::string& key, const std::vector<double>& fallback, const Range& range);
  /// A list of three-number lists.
  std::vector<Eigen::Vector3d> vector3_list(const std::string& key, std::size_t min_size);
  /// A rows × cols matrix given as a list of rows.
  Eigen::MatrixXd matrix(const std::string& key, Eigen::Index rows, Eigen::Index cols);

  /// A sub-object; a missing key reads as an empty object (all defaults).
  JsonReader object(const std::string& key);
  /// A list of objects, a reader each (paths key[0], key[1], ...); a missing key: none.
  std::vector<JsonReader> objects(const std::string& key);
  /// The raw value, marked as known (nullptr when absent); recorded as given.
  const nlohmann::json* raw(const std::string& key);

  /// Throws for the first key no read asked for, suggesting the nearest known one.
  void finish() const;

  std::string key_path(const std::string& key) const;
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  [[noreturn]] void fail_value(const std::string& key, const nlohmann::json& value,
                               const std::string& expectation) const;

 private:
  const nlohmann::json* find(const std::string& key);
  double as_number(const std::string& key, const nlohmann::json& value, const Range& range) const;

  const nlohmann::json& node_;
  std::string path_;
  std::string source_;
  nlohmann::json& resolved_;
  std::set<std::string> known_;
};

}  // namespace delta
