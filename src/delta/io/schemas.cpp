#include "delta/io/schemas.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validator.hpp>

#include "delta/io/json_reader.hpp"
#include "generated_schemas.hpp"

namespace delta {

namespace {

using Json = nlohmann::json;

struct CompiledSchema {
  Json document;
  valijson::Schema schema;
};

const CompiledSchema& compiled(SchemaId id) {
  static std::map<SchemaId, CompiledSchema> cache;
  static std::mutex mutex;
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(id);
  if (it == cache.end()) {
    const char* text = id == SchemaId::config            ? generated::kConfigSchema
                       : id == SchemaId::summary         ? generated::kSummarySchema
                       : id == SchemaId::identify_report ? generated::kIdentifyReportSchema
                       : id == SchemaId::recording       ? generated::kRecordingSchema
                                                         : generated::kSweepSchema;
    it = cache.try_emplace(id).first;
    it->second.document = Json::parse(text);
    valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
    valijson::adapters::NlohmannJsonAdapter adapter(it->second.document);
    parser.populateSchema(adapter, it->second.schema);
  }
  return it->second;
}

// ---- Reading the schema along a document path ----------------------------------------------

// A node's "type": the string, or the first non-null entry of a list of types.
std::string schema_type(const Json& node) {
  if (!node.is_object() || !node.contains("type")) return "";
  const Json& type = node["type"];
  if (type.is_string()) return type.get<std::string>();
  if (type.is_array()) {
    for (const Json& t : type) {
      if (t.is_string() && t != "null") return t.get<std::string>();
    }
  }
  return "";
}

const Json* resolve(const Json& root, const Json* node) {
  for (int depth = 0; node && node->is_object() && node->contains("$ref") && depth < 8; ++depth) {
    const std::string ref = (*node)["$ref"].get<std::string>();
    if (ref.rfind("#/", 0) != 0) return nullptr;
    const Json::json_pointer pointer(ref.substr(1));
    node = root.contains(pointer) ? &root.at(pointer) : nullptr;
  }
  return node;
}

// Does `value` satisfy an `if` of the form {properties: {k: {const: v}}, required: [...]}?
bool if_matches(const Json& condition, const Json& value) {
  if (!value.is_object()) return false;
  if (condition.contains("required")) {
    for (const Json& key : condition["required"]) {
      if (!value.contains(key.get<std::string>())) return false;
    }
  }
  if (condition.contains("properties")) {
    for (const auto& [key, rule] : condition["properties"].items()) {
      if (value.contains(key) && rule.contains("const") && value[key] != rule["const"]) return false;
    }
  }
  return true;
}

// The subschemas that apply to an object value: the node and the `then` of each matching `if`.
std::vector<const Json*> object_schemas(const Json& root, const Json* node, const Json& value) {
  std::vector<const Json*> out;
  node = resolve(root, node);
  if (!node || !node->is_object()) return out;
  if (node->contains("oneOf") && value.is_object()) {
    for (const Json& alternative : (*node)["oneOf"]) {
      const Json* a = resolve(root, &alternative);
      if (a && schema_type(*a) == "object") return object_schemas(root, a, value);
    }
  }
  out.push_back(node);
  if (node->contains("allOf")) {
    for (const Json& part : (*node)["allOf"]) {
      if (part.contains("if") && part.contains("then") && if_matches(part["if"], value)) {
        if (const Json* then = resolve(root, &part["then"])) out.push_back(then);
      }
    }
  }
  return out;
}

const Json* property_schema(const Json& root, const std::vector<const Json*>& schemas, const std::string& key) {
  for (auto it = schemas.rbegin(); it != schemas.rend(); ++it) {  // the most specific first
    if ((*it)->contains("properties") && (**it)["properties"].contains(key)) {
      return resolve(root, &(**it)["properties"][key]);
    }
  }
  for (auto it = schemas.rbegin(); it != schemas.rend(); ++it) {  // a map: every key has one schema
    if ((*it)->contains("additionalProperties") && (**it)["additionalProperties"].is_object()) {
      return resolve(root, &(**it)["additionalProperties"]);
    }
  }
  return nullptr;
}

const Json* item_schema(const Json& root, const Json* node) {
  node = resolve(root, node);
  if (!node) return nullptr;
  if (node->contains("items")) return resolve(root, &(*node)["items"]);
  if (node->contains("oneOf")) {
    for (const Json& alternative : (*node)["oneOf"]) {
      const Json* a = resolve(root, &alternative);
      if (a && a->contains("items")) return resolve(root, &(*a)["items"]);
    }
  }
  return nullptr;
}

std::string join_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

// ---- Describing a rule ------------------------------------------------------------------------

// The numeric bounds of a schema node as the loader's Range.
Range range_of(const Json& node) {
  Range range;
  if (node.contains("minimum")) range.min = node["minimum"].get<double>();
  if (node.contains("exclusiveMinimum")) {
    range.min = node["exclusiveMinimum"].get<double>();
    range.min_exclusive = true;
  }
  if (node.contains("maximum")) range.max = node["maximum"].get<double>();
  if (node.contains("exclusiveMaximum")) {
    range.max = node["exclusiveMaximum"].get<double>();
    range.max_exclusive = true;
  }
  return range;
}

std::string range_text(const Json& node) {
  const Range range = range_of(node);
  std::string text;
  if (std::isfinite(range.min)) text += std::string(range.min_exclusive ? " > " : " >= ") + format_number(range.min);
  if (std::isfinite(range.max)) text += std::string(text.empty() ? " " : " and ") + (range.max_exclusive ? "< " : "<= ") + format_number(range.max);
  return text;
}

std::string describe_rule(const Json& root, const Json* node, bool plural = false) {
  node = resolve(root, node);
  if (!node || !node->is_object()) return "a valid value";
  if (node->contains("enum")) {
    std::string text = "one of ";
    for (const Json& choice : (*node)["enum"]) {
      text += (text.size() > 7 ? ", " : "") + describe_json_value(choice);
    }
    return text;
  }
  if (node->contains("const")) return describe_json_value((*node)["const"]);
  if (node->contains("oneOf")) {
    std::string text;
    for (const Json& alternative : (*node)["oneOf"]) {
      text += (text.empty() ? "" : " or ") + describe_rule(root, &alternative, plural);
    }
    return text;
  }
  const std::string type = schema_type(*node);
  if (type == "number") return std::string(plural ? "numbers" : "a number") + range_text(*node);
  if (type == "integer") return std::string(plural ? "integers" : "an integer") + range_text(*node);
  if (type == "string") return plural ? "strings" : "a string";
  if (type == "boolean") return plural ? "booleans" : "true or false";
  if (type == "object") return plural ? "objects" : "an object";
  if (type == "array") {
    std::string count;
    if (node->contains("minItems") && node->contains("maxItems") && (*node)["minItems"] == (*node)["maxItems"]) {
      count = std::to_string((*node)["minItems"].get<int>()) + " ";
    } else if (node->contains("minItems")) {
      count = "at least " + std::to_string((*node)["minItems"].get<int>()) + " ";
    }
    const Json* items = node->contains("items") ? &(*node)["items"] : nullptr;
    std::string what = items ? describe_rule(root, items, true) : "values";
    const auto range_start = what.find(" >");
    if (range_start != std::string::npos && what.rfind("numbers", 0) == 0) {
      what = "numbers" + what.substr(range_start);  // "numbers >= 0"
    }
    return (plural ? "arrays of " : "an array of ") + count + what;
  }
  return "a valid value";
}

// The keys of a oneOf whose alternatives each only require keys ({"required": [...]}: give
// exactly one of them), or empty.
std::vector<std::string> exclusive_keys(const Json& node) {
  std::vector<std::string> keys;
  if (!node.contains("oneOf")) return keys;
  for (const Json& alternative : node["oneOf"]) {
    if (!alternative.is_object() || alternative.size() != 1 || !alternative.contains("required") ||
        alternative["required"].size() != 1) {
      return {};
    }
    keys.push_back(alternative["required"][0].get<std::string>());
  }
  return keys;
}

// Where the value breaks its rule: the most specific sentence we can make.
std::string violation(const Json& root, const Json* node, const Json& value) {
  node = resolve(root, node);
  if (!node) return "invalid";
  if (const std::vector<std::string> keys = exclusive_keys(*node); !keys.empty() && value.is_object()) {
    std::string text = "expected exactly one of ", given;
    int count = 0;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      text += (i == 0 ? "" : i + 1 == keys.size() ? " or " : ", ") + ("`" + keys[i] + "`");
      if (value.contains(keys[i])) {
        given += (count++ ? " and `" : "`") + keys[i] + "`";
      }
    }
    if (count == 0) return text + ", got neither";
    return text + ", got " + given + " (set the one you do not mean to null)";
  }
  if (node->contains("enum")) {
    std::string text = "expected " + describe_rule(root, node);
    if (value.is_string()) {
      std::vector<std::string> choices;
      for (const Json& c : (*node)["enum"]) {
        if (c.is_string()) choices.push_back(c.get<std::string>());
      }
      const std::string near = nearest_word(value.get<std::string>(), choices);
      if (!near.empty()) text += " (did you mean `" + near + "`?)";
    }
    return text;
  }
  const std::string type = schema_type(*node);
  const bool number_rule = type == "number" || type == "integer";
  if (number_rule && value.is_number() && !(type == "integer" && !value.is_number_integer())) {
    const std::string broken = range_of(*node).violation(value.get<double>());
    if (!broken.empty()) return broken;
  }
  if (node->contains("oneOf") && value.is_number()) {
    for (const Json& alternative : (*node)["oneOf"]) {
      const Json* a = resolve(root, &alternative);
      if (a && (schema_type(*a) == "number" || schema_type(*a) == "integer")) {
        const std::string inner = violation(root, a, value);
        if (inner.rfind("must be", 0) == 0) return inner;
      }
    }
  }
  if (type == "object" && value.is_object() && node->contains("minProperties") &&
      value.size() < (*node)["minProperties"].get<std::size_t>()) {
    return "expected at least " + std::to_string((*node)["minProperties"].get<std::size_t>()) + " entry, got none";
  }
  std::string got;
  if (type == "array" && value.is_array()) {
    got = ", got " + std::to_string(value.size()) + " value" + (value.size() == 1 ? "" : "s");
  } else if (!type.empty() && !(number_rule && value.is_number())) {
    got = std::string(", got ") + json_type_name(value);
  }
  return "expected " + describe_rule(root, node) + got;
}

// ---- The walk for unknown keys (valijson names only the first per object) ----------------------

// A key that belongs one or two levels down (`kp` given at the top for `controller.kp`): the
// dotted path from `schemas` to a property of that name, or empty.
std::string deeper_key(const Json& root, const std::vector<const Json*>& schemas, const std::string& key, int levels) {
  if (levels == 0) return {};
  for (const Json* s : schemas) {
    if (!s->contains("properties")) continue;
    for (const auto& [name, rule] : (*s)["properties"].items()) {
      const Json* child = resolve(root, &rule);
      if (!child || !child->is_object()) continue;
      const std::vector<const Json*> inner = object_schemas(root, child, Json::object());
      for (const Json* c : inner) {
        if (c->contains("properties") && (*c)["properties"].contains(key)) return name + "." + key;
      }
      const std::string deeper = deeper_key(root, inner, key, levels - 1);
      if (!deeper.empty()) return name + "." + deeper;
    }
  }
  return {};
}

void find_unknown_keys(const Json& root, const Json* node, const Json& value, const std::string& path,
                       std::vector<std::string>& problems) {
  node = resolve(root, node);
  if (!node) return;
  if (value.is_object()) {
    const std::vector<const Json*> schemas = object_schemas(root, node, value);
    bool closed = false;
    std::vector<std::string> candidates;
    for (const Json* s : schemas) {
      if (s->contains("additionalProperties") && (*s)["additionalProperties"] == false) closed = true;
      if (s->contains("properties")) {
        for (const auto& [key, rule] : (*s)["properties"].items()) candidates.push_back(key);
      }
    }
    for (const auto& [key, member] : value.items()) {
      const Json* child = property_schema(root, schemas, key);
      if (!child && closed && std::find(candidates.begin(), candidates.end(), key) == candidates.end()) {
        std::string near = nearest_word(key, candidates);
        if (near.empty()) {
          const std::string deeper = deeper_key(root, schemas, key, 2);
          if (!deeper.empty()) near = join_path(path, deeper);
        }
        problems.push_back(join_path(path, key) + ": unknown key" +
                           (near.empty() ? std::string() : " (did you mean `" + near + "`?)"));
      } else if (child) {
        find_unknown_keys(root, child, member, join_path(path, key), problems);
      }
    }
  } else if (value.is_array()) {
    const Json* items = item_schema(root, node);
    if (!items) return;
    for (std::size_t i = 0; i < value.size(); ++i) {
      find_unknown_keys(root, items, value[i], path + "[" + std::to_string(i) + "]", problems);
    }
  }
}

// valijson's context ["<root>", "[plant]", "[masses]", "[0]"] → the value, its schema, "plant.masses[0]".
struct Located {
  const Json* value = nullptr;
  const Json* schema = nullptr;
  std::string path;
};
Located locate(const Json& root, const Json& document, const std::vector<std::string>& context) {
  Located at{&document, &root, ""};
  for (std::size_t i = 1; i < context.size(); ++i) {
    const std::string& element = context[i];
    if (element.size() < 2 || element.front() != '[' || element.back() != ']') return at;
    const std::string name = element.substr(1, element.size() - 2);
    if (at.value->is_object() && at.value->contains(name)) {
      at.schema = at.schema ? property_schema(root, object_schemas(root, at.schema, *at.value), name) : nullptr;
      at.value = &(*at.value)[name];
      at.path = join_path(at.path, name);
    } else if (at.value->is_array() && !name.empty() && std::all_of(name.begin(), name.end(), ::isdigit)) {
      const std::size_t index = std::stoul(name);
      if (index >= at.value->size()) return at;
      at.schema = at.schema ? item_schema(root, at.schema) : nullptr;
      at.value = &(*at.value)[index];
      at.path += "[" + name + "]";
    } else {
      return at;
    }
  }
  return at;
}

bool is_chain_message(const std::string& description) {
  static const char* const kChains[] = {
      "Failed to validate against schema associated with property name",
      "Failed to validate item #",
      "Failed to validate against a conditional schema",
      "Failed to validate against child schema",
      "Failed to validate against additional properties schema",
      "Object contains a property that could not be validated",  // reported by find_unknown_keys
  };
  for (const char* chain : kChains) {
    if (description.rfind(chain, 0) == 0) return true;
  }
  return false;
}

}  // namespace

Json without_nulls(const Json& document) {
  if (document.is_object()) {
    Json out = Json::object();
    for (const auto& [key, value] : document.items()) {
      if (!value.is_null()) out[key] = without_nulls(value);
    }
    return out;
  }
  if (document.is_array()) {
    Json out = Json::array();
    for (const Json& value : document) out.push_back(without_nulls(value));
    return out;
  }
  return document;
}

const Json& schema_document(SchemaId id) { return compiled(id).document; }

// ---- SubtreeValidator ----------------------------------------------------------------------------

struct SubtreeValidator::Part {
  std::vector<std::string> path;  // the subtree's keys from the document's root
  Json schema_document;           // its part of the schema, with the root's definitions ($ref targets)
  valijson::Schema schema;
};

namespace {

// A schema node that constrains only its keys and each key's own value: a document node under it
// is valid exactly when its key set is allowed and each value is valid under its own property.
bool constrains_keys_only(const Json& node) {
  static const std::set<std::string> allowed = {"type", "properties", "additionalProperties", "required", "description",
                                                "title", "default", "$schema", "$id", "definitions"};
  if (!node.is_object() || node.value("type", "") != "object") return false;
  for (const auto& [key, value] : node.items()) {
    if (!allowed.count(key)) return false;
  }
  return true;
}

std::vector<std::string> dotted(const std::string& path) {
  std::vector<std::string> keys;
  for (std::size_t start = 0;;) {
    const std::size_t dot = path.find('.', start);
    keys.push_back(path.substr(start, dot - start));
    if (dot == std::string::npos) return keys;
    start = dot + 1;
  }
}

const Json* subtree(const Json& document, const std::vector<std::string>& path) {
  const Json* node = &document;
  for (const std::string& key : path) {
    if (!node->is_object() || !node->contains(key)) return nullptr;
    node = &(*node)[key];
  }
  return node;
}

}  // namespace

SubtreeValidator::SubtreeValidator(SchemaId id, const Json& base, const std::vector<std::string>& paths) : id_(id) {
  if (!schema_problems(base, id).empty()) return;  // an invalid base: every document is validated whole
  const Json& root = compiled(id).document;
  const Json clean = id == SchemaId::config ? without_nulls(base) : base;
  std::vector<std::pair<std::vector<std::string>, const Json*>> found;  // each subtree and its schema
  for (const std::string& path : paths) {
    const std::vector<std::string> keys = dotted(path);
    std::vector<std::string> prefix;
    const Json* node = resolve(root, &root);
    const Json* value = &clean;
    for (std::size_t k = 0; k < keys.size() && node; ++k) {
      if (!constrains_keys_only(*node) || !node->contains("properties") || !(*node)["properties"].contains(keys[k])) break;
      const bool leaf = k + 1 == keys.size();
      // Above the leaf, only through objects the base has (a key created there changes a key set).
      if (!leaf && !(value->is_object() && value->contains(keys[k]) && (*value)[keys[k]].is_object())) break;
      node = resolve(root, &(*node)["properties"][keys[k]]);
      if (!leaf) value = &(*value)[keys[k]];
      prefix.push_back(keys[k]);
    }
    if (prefix.empty() || !node) return;  // the whole document: no shortcut
    found.emplace_back(prefix, node);
  }
  // A subtree inside another is validated with it.
  for (const auto& entry : found) {
    const auto& path = entry.first;  // not a structured binding: clang 14 cannot capture one in a lambda
    const auto& node = entry.second;
    const bool inside = std::any_of(found.begin(), found.end(), [&](const auto& other) {
      return other.first.size() < path.size() && std::equal(other.first.begin(), other.first.end(), path.begin());
    });
    const bool repeated = std::any_of(parts_.begin(), parts_.end(), [&](const auto& part) { return part->path == path; });
    if (inside || repeated) continue;
    auto part = std::make_unique<Part>();
    part->path = path;
    part->schema_document = *node;
    if (root.contains("definitions")) part->schema_document["definitions"] = root["definitions"];
    valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
    valijson::adapters::NlohmannJsonAdapter adapter(part->schema_document);
    parser.populateSchema(adapter, part->schema);
    parts_.push_back(std::move(part));
  }
  usable_ = !parts_.empty();
}

SubtreeValidator::~SubtreeValidator() = default;

bool SubtreeValidator::valid(const Json& document) const {
  if (!usable_) return false;
  for (const std::unique_ptr<Part>& part : parts_) {
    const Json* value = subtree(document, part->path);
    if (!value || value->is_null()) return false;  // a key removed: the whole document decides
    const Json clean = id_ == SchemaId::config ? without_nulls(*value) : *value;
    valijson::Validator validator(valijson::Validator::kStrongTypes);
    valijson::adapters::NlohmannJsonAdapter adapter(clean);
    if (!validator.validate(part->schema, adapter, nullptr)) return false;
  }
  return true;
}

std::vector<std::string> SubtreeValidator::roots() const {
  std::vector<std::string> roots;
  if (!usable_) return {""};
  for (const std::unique_ptr<Part>& part : parts_) {
    std::string text;
    for (const std::string& key : part->path) text += (text.empty() ? "" : ".") + key;
    roots.push_back(text);
  }
  return roots;
}

std::vector<std::string> schema_problems(const Json& input, SchemaId id) {
  const CompiledSchema& c = compiled(id);
  const Json document = id == SchemaId::config ? without_nulls(input) : input;  // null = "not given" in a config only
  valijson::Validator validator(valijson::Validator::kStrongTypes);
  valijson::ValidationResults results;
  valijson::adapters::NlohmannJsonAdapter adapter(document);
  std::vector<std::string> problems;
  if (validator.validate(c.schema, adapter, &results)) return problems;

  // (path, line): a line about a value whose parts have their own lines is dropped (a oneOf
  // that failed because of one element, say); the rest is sorted by path.
  struct Found {
    std::string path, line;
    bool alternatives = false;  // about a oneOf: superseded by a line about one of its parts
    bool operator<(const Found& o) const { return std::tie(path, line) < std::tie(o.path, o.line); }
    bool operator==(const Found& o) const { return path == o.path && line == o.line; }
  };
  std::vector<Found> found;
  find_unknown_keys(c.document, &c.document, document, "", problems);
  for (const std::string& line : problems) found.push_back({line.substr(0, line.find(':')), line});
  problems.clear();
  for (const valijson::ValidationResults::Error& error : results) {
    if (is_chain_message(error.description)) continue;
    const Located at = locate(c.document, document, error.context);
    std::string line;
    const std::string& d = error.description;
    if (d.rfind("Missing required property '", 0) == 0) {
      const std::string key = d.substr(27, d.find('\'', 27) - 27);
      const std::vector<const Json*> schemas = object_schemas(c.document, at.schema, *at.value);
      // One of a "give exactly one of" set: the set's own line says it (violation).
      const bool one_of_a_set = std::any_of(schemas.begin(), schemas.end(), [&](const Json* schema) {
        const std::vector<std::string> keys = exclusive_keys(*schema);
        return std::find(keys.begin(), keys.end(), key) != keys.end();
      });
      if (one_of_a_set) continue;
      const Json* child = property_schema(c.document, schemas, key);
      line = join_path(at.path, key) + ": missing (expected " + describe_rule(c.document, child) + ")";
    } else if (d.rfind("Target should not validate against schema specified in 'not'", 0) == 0 &&
               at.schema && at.schema->contains("not") && (*at.schema)["not"].contains("required")) {
      std::string keys;
      for (const Json& key : (*at.schema)["not"]["required"]) keys += (keys.empty() ? "" : " or ") + key.get<std::string>();
      line = (at.path.empty() ? std::string("(top level)") : at.path) + ": give either " + keys + ", not both";
    } else {
      line = (at.path.empty() ? std::string("(top level)") : at.path) + " = " + describe_json_value(*at.value) + ": " +
             (at.schema ? violation(c.document, at.schema, *at.value) : d);
    }
    std::string path = at.path;
    if (d.rfind("Missing required property '", 0) == 0) path = line.substr(0, line.find(':'));
    const bool alternatives = at.schema && (at.schema->contains("oneOf") || at.schema->contains("anyOf")) &&
                              exclusive_keys(*at.schema).empty();
    found.push_back({path, line, alternatives});
  }
  std::sort(found.begin(), found.end());
  found.erase(std::unique(found.begin(), found.end()), found.end());
  for (const Found& f : found) {
    const bool has_parts = f.alternatives && std::any_of(found.begin(), found.end(), [&](const Found& other) {
      return other.path.size() > f.path.size() && other.path.compare(0, f.path.size(), f.path) == 0 &&
             (f.path.empty() || other.path[f.path.size()] == '.' || other.path[f.path.size()] == '[');
    });
    if (!has_parts) problems.push_back(f.line);
  }
  if (problems.empty()) problems.push_back("(top level): does not match the schema");  // cannot happen silently
  return problems;
}

namespace {

void list_keys(const Json& root, const Json* node, const std::string& path, int depth,
               std::vector<std::pair<std::string, std::string>>& keys) {
  node = resolve(root, node);
  if (!node || !node->is_object() || depth > 8) return;
  std::vector<const Json*> parts{node};
  for (const char* combinator : {"oneOf", "anyOf"}) {
    if (!node->contains(combinator)) continue;
    for (const Json& alternative : (*node)[combinator]) {
      if (const Json* a = resolve(root, &alternative); a && a->is_object() && a->contains("properties")) parts.push_back(a);
    }
  }
  if (node->contains("allOf")) {
    for (const Json& part : (*node)["allOf"]) {
      if (part.contains("then")) {
        if (const Json* then = resolve(root, &part["then"])) parts.push_back(then);
      }
    }
  }
  for (const Json* part : parts) {
    if (!part->contains("properties")) continue;
    for (const auto& [key, child] : (*part)["properties"].items()) {
      if (key == "$schema") continue;
      const std::string full = path.empty() ? key : path + "." + key;
      if (std::any_of(keys.begin(), keys.end(), [&](const auto& k) { return k.first == full; })) continue;
      const Json* rule = resolve(root, &child);
      std::string description;
      if (rule && rule->is_object() && rule->contains("description") && (*rule)["description"].is_string()) {
        description = (*rule)["description"].get<std::string>();
      } else if (child.contains("description") && child["description"].is_string()) {
        description = child["description"].get<std::string>();
      }
      keys.emplace_back(full, description);
      list_keys(root, &child, full, depth + 1, keys);
    }
  }
}

}  // namespace

std::vector<std::pair<std::string, std::string>> schema_keys(SchemaId id) {
  const Json& root = schema_document(id);
  std::vector<std::pair<std::string, std::string>> keys;
  list_keys(root, &root, "", 0, keys);
  return keys;
}

}  // namespace delta
