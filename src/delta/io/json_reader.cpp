#include "delta/io/json_reader.hpp"

#include <algorithm>
#include <set>
#include <cmath>
#include <sstream>

#include "delta/errors.hpp"

namespace delta {

std::string describe_json_value(const nlohmann::json& value) {
  std::string text = value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

const char* json_type_name(const nlohmann::json& value) {
  if (value.is_string()) return "a string";
  if (value.is_boolean()) return "a boolean";
  if (value.is_number()) return "a number";
  if (value.is_array()) return "an array";
  if (value.is_object()) return "an object";
  return "null";
}

namespace {
const auto& describe = describe_json_value;
const auto& type_name = json_type_name;
}  // namespace

std::string Range::violation(double x) const {
  if (!std::isfinite(x)) return "must be a finite number";
  if (min_exclusive ? !(x > min) : !(x >= min)) {
    return std::string("must be ") + (min_exclusive ? "> " : ">= ") + format_number(min);
  }
  if (max_exclusive ? !(x < max) : !(x <= max)) {
    return std::string("must be ") + (max_exclusive ? "< " : "<= ") + format_number(max);
  }
  return {};
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string nearest_word(const std::string& word, const std::vector<std::string>& candidates) {
  // The same quantity first: `theta` means `theta_deg` (the word with its unit), not `dtheta` (a
  // rate, one letter away); `theta_rad` also means `theta_deg` (the same stem, another unit).
  static const std::set<std::string> kUnits{"deg", "rad", "hz", "s", "ms", "us", "m", "mm", "cm", "g", "kg", "n", "nm", "nmm", "Hz", "N", "Nm"};
  const auto stem = [](const std::string& name) { return name.substr(0, name.rfind('_')); };
  const std::size_t underscore = word.rfind('_');
  const bool word_has_unit = underscore != std::string::npos && kUnits.count(word.substr(underscore + 1)) > 0;
  std::string same_quantity;
  for (const std::string& candidate : candidates) {
    const bool with_unit = candidate.rfind(word + "_", 0) == 0;
    const bool other_unit = word_has_unit && candidate.find('_') != std::string::npos && stem(word) == stem(candidate);
    if (word.size() >= 3 && (with_unit || other_unit) &&
        (same_quantity.empty() || candidate.size() < same_quantity.size())) {
      same_quantity = candidate;
    }
  }
  if (!same_quantity.empty()) return same_quantity;
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(3, word.size() / 2) + 1;
  for (const std::string& candidate : candidates) {
    const std::size_t distance = edit_distance(word, candidate);
    if (distance < best_distance) {
      best_distance = distance;
      best = candidate;
    }
  }
  return best;
}

JsonReader::JsonReader(const nlohmann::json& node, std::string path, std::string source,
                       nlohmann::json& resolved)
    : node_(node), path_(std::move(path)), source_(std::move(source)), resolved_(resolved) {
  if (!node_.is_object() && !node_.is_null()) {
    throw InputError(source_ + ": " + (path_.empty() ? std::string("the document") : path_) +
                     ": expected an object, got " + type_name(node_));
  }
  if (!resolved_.is_object()) resolved_ = nlohmann::json::object();
}

std::string JsonReader::key_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void JsonReader::fail(const std::string& key, const std::string& message) const {
  throw InputError(source_ + ": " + key_path(key) + ": " + message);
}

void JsonReader::fail_value(const std::string& key, const nlohmann::json& value,
                            const std::string& expectation) const {
  throw InputError(source_ + ": " + key_path(key) + " = " + describe(value) + ": " + expectation);
}

bool JsonReader::has(const std::string& key) const {
  if (!node_.is_object()) return false;
  const auto it = node_.find(key);
  return it != node_.end() && !it->is_null();
}

const nlohmann::json* JsonReader::find(const std::string& key) {
  known_.insert(key);
  if (!node_.is_object()) return nullptr;
  const auto it = node_.find(key);
  return (it == node_.end() || it->is_null()) ? nullptr : &*it;  // null = not given
}

double JsonReader::as_number(const std::string& key, const nlohmann::json& value,
                             const Range& range) const {
  if (!value.is_number()) fail_value(key, value, std::string("expected a number, got ") + type_name(value));
  const double x = value.get<double>();
  const std::string broken = range.violation(x);
  if (!broken.empty()) fail_value(key, value, broken);
  return x;
}

double JsonReader::number(const std::string& key, double fallback, const Range& range) {
  const nlohmann::json* value = find(key);
  const double x = value ? as_number(key, *value, range) : fallback;
  resolved_[key] = x;
  return x;
}

double JsonReader::required_number(const std::string& key, const Range& range) {
  const nlohmann::json* value = find(key);
  if (!value) fail(key, "missing (expected a number)");
  const double x = as_number(key, *value, range);
  resolved_[key] = x;
  return x;
}

std::optional<double> JsonReader::optional_number(const std::string& key, const Range& range) {
  const nlohmann::json* value = find(key);
  if (!value || value->is_null()) return std::nullopt;
  const double x = as_number(key, *value, range);
  resolved_[key] = x;
  return x;
}

long JsonReader::integer(const std::string& key, long fallback, const Range& range) {
  const nlohmann::json* value = find(key);
  long x = fallback;
  if (value) {
    if (!value->is_number_integer()) {
      fail_value(key, *value, std::string("expected an integer, got ") + type_name(*value));
    }
    x = value->get<long>();
    const std::string broken = range.violation(static_cast<double>(x));
    if (!broken.empty()) fail_value(key, *value, broken);
  }
  resolved_[key] = x;
  return x;
}

bool JsonReader::boolean(const std::string& key, bool fallback) {
  const nlohmann::json* value = find(key);
  bool x = fallback;
  if (value) {
    if (!value->is_boolean()) fail_value(key, *value, std::string("expected true or false, got ") + type_name(*value));
    x = value->get<bool>();
  }
  resolved_[key] = x;
  return x;
}

std::string JsonReader::text(const std::string& key, const std::string& fallback,
                             const std::vector<std::string>& choices) {
  const nlohmann::json* value = find(key);
  std::string x = fallback;
  if (value) {
    if (!value->is_string()) fail_value(key, *value, std::string("expected a string, got ") + type_name(*value));
    x = value->get<std::string>();
    if (!choices.empty() && std::find(choices.begin(), choices.end(), x) == choices.end()) {
      std::string list;
      for (const std::string& choice : choices) list += (list.empty() ? "" : " | ") + choice;
      const std::string near = nearest_word(x, choices);
      fail_value(key, *value, "expected one of " + list +
                                  (near.empty() ? std::string() : " (did you mean `" + near + "`?)"));
    }
  }
  resolved_[key] = x;
  return x;
}

std::optional<std::string> JsonReader::optional_text(const std::string& key) {
  const nlohmann::json* value = find(key);
  if (!value) return std::nullopt;
  if (!value->is_string()) fail_value(key, *value, std::string("expected a string, got ") + type_name(*value));
  resolved_[key] = *value;
  return value->get<std::string>();
}

Eigen::Vector3d JsonReader::vector3(const std::string& key, const Eigen::Vector3d& fallback,
                                    const Range& range, bool allow_scalar) {
  const nlohmann::json* value = find(key);
  Eigen::Vector3d x = fallback;
  if (value) {
    if (allow_scalar && value->is_number()) {
      x.setConstant(as_number(key, *value, range));
    } else if (value->is_array() && value->size() == 3) {
      for (int i = 0; i < 3; ++i) {
        x[i] = as_number(key + "[" + std::to_string(i) + "]", (*value)[static_cast<std::size_t>(i)], range);
      }
    } else {
      fail_value(key, *value, std::string("expected ") + (allow_scalar ? "a number or " : "") +
                                  "an array of 3 numbers");
    }
  }
  // The user's form is kept: a scalar given stays a scalar in the resolved config.
  if (value && allow_scalar && value->is_number()) {
    resolved_[key] = x[0];
  } else {
    resolved_[key] = {x[0], x[1], x[2]};
  }
  return x;
}

Eigen::Vector3d JsonReader::required_vector3(const std::string& key, const Range& range) {
  if (!has(key)) {
    known_.insert(key);
    fail(key, "missing (expected an array of 3 numbers)");
  }
  return vector3(key, Eigen::Vector3d::Zero(), range);
}

std::vector<double> JsonReader::numbers(const std::string& key, const Range& range,
                                        std::size_t min_size) {
  const nlohmann::json* value = find(key);
  if (!value) fail(key, "missing (expected an array of numbers)");
  if (!value->is_array() || value->size() < min_size) {
    fail_value(key, *value, "expected an array of at least " + std::to_string(min_size) + " numbers");
  }
  std::vector<double> x;
  for (std::size_t i = 0; i < value->size(); ++i) {
    x.push_back(as_number(key + "[" + std::to_string(i) + "]", (*value)[i], range));
  }
  resolved_[key] = x;
  return x;
}

std::vector<double> JsonReader::numbers(const std::string& key, const std::vector<double>& fallback,
                                        const Range& range) {
  if (!has(key)) {
    find(key);  // known
    resolved_[key] = fallback;
    return fallback;
  }
  std::vector<double> x = numbers(key, range, fallback.size());
  if (x.size() != fallback.size()) {
    fail_value(key, *find(key), "expected an array of " + std::to_string(fallback.size()) + " numbers, got " +
                                    std::to_string(x.size()));
  }
  return x;
}

std::vector<Eigen::Vector3d> JsonReader::vector3_list(const std::string& key, std::size_t min_size) {
  const nlohmann::json* value = find(key);
  if (!value) fail(key, "missing (expected an array of [x, y, z] points)");
  if (!value->is_array() || value->size() < min_size) {
    fail_value(key, *value, "expected an array of at least " + std::to_string(min_size) + " [x, y, z] points");
  }
  std::vector<Eigen::Vector3d> points;
  for (std::size_t i = 0; i < value->size(); ++i) {
    const nlohmann::json& item = (*value)[i];
    const std::string item_key = key + "[" + std::to_string(i) + "]";
    if (!item.is_array() || item.size() != 3) fail_value(item_key, item, "expected an array of 3 numbers");
    Eigen::Vector3d point;
    for (std::size_t k = 0; k < 3; ++k) {
      point[static_cast<Eigen::Index>(k)] = as_number(item_key + "[" + std::to_string(k) + "]", item[k], Range::any());
    }
    points.push_back(point);
  }
  resolved_[key] = *value;
  return points;
}

Eigen::MatrixXd JsonReader::matrix(const std::string& key, Eigen::Index rows, Eigen::Index cols) {
  const nlohmann::json* value = find(key);
  if (!value) fail(key, "missing (expected " + std::to_string(rows) + " rows of " + std::to_string(cols) + " numbers)");
  const std::string shape = std::to_string(rows) + " rows of " + std::to_string(cols) + " numbers";
  if (!value->is_array() || static_cast<Eigen::Index>(value->size()) != rows) {
    fail_value(key, *value, "expected " + shape);
  }
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const nlohmann::json& row = (*value)[static_cast<std::size_t>(i)];
    const std::string row_key = key + "[" + std::to_string(i) + "]";
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols) {
      fail_value(row_key, row, "expected " + std::to_string(cols) + " numbers");
    }
    for (Eigen::Index j = 0; j < cols; ++j) {
      m(i, j) = as_number(row_key + "[" + std::to_string(j) + "]", row[static_cast<std::size_t>(j)], Range::any());
    }
  }
  resolved_[key] = *value;
  return m;
}

JsonReader JsonReader::object(const std::string& key) {
  static const nlohmann::json kEmpty = nlohmann::json::object();
  const nlohmann::json* value = find(key);
  if (value && !value->is_object()) {
    fail_value(key, *value, std::string("expected an object, got ") + type_name(*value));
  }
  return JsonReader(value ? *value : kEmpty, key_path(key), source_, resolved_[key]);
}

std::vector<JsonReader> JsonReader::objects(const std::string& key) {
  std::vector<JsonReader> readers;
  const nlohmann::json* value = find(key);
  if (!value) return readers;
  if (!value->is_array()) fail_value(key, *value, std::string("expected a list of objects, got ") + type_name(*value));
  nlohmann::json& resolved = resolved_[key];
  resolved = nlohmann::json::array();
  for (std::size_t i = 0; i < value->size(); ++i) resolved.push_back(nlohmann::json::object());  // no growth after this
  for (std::size_t i = 0; i < value->size(); ++i) {
    const std::string element = key + "[" + std::to_string(i) + "]";
    if (!(*value)[i].is_object()) {
      fail_value(element, (*value)[i], std::string("expected an object, got ") + type_name((*value)[i]));
    }
    readers.emplace_back((*value)[i], key_path(element), source_, resolved[i]);
  }
  return readers;
}

const nlohmann::json* JsonReader::raw(const std::string& key) {
  const nlohmann::json* value = find(key);
  if (value) resolved_[key] = *value;
  return value;
}

void JsonReader::finish() const {
  if (!node_.is_object()) return;
  const std::vector<std::string> candidates(known_.begin(), known_.end());
  for (const auto& [key, value] : node_.items()) {
    if (known_.count(key) || value.is_null()) continue;
    const std::string near = nearest_word(key, candidates);
    fail(key, "unknown key" + (near.empty() ? std::string() : " (did you mean `" + near + "`?)"));
  }
}

}  // namespace delta
