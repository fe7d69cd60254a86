#pragma once
// The JSON Schemas of schemas/ (compiled into the program) and validation against them with
// valijson. The schemas are the contract: config.schema.json lists every key the loader
// accepts; summary and identify-report describe what delta-sim writes.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace delta {

enum class SchemaId { config, summary, identify_report, sweep, recording };

/// The schema document, as shipped in schemas/.
const nlohmann::json& schema_document(SchemaId id);

/// Every way `document` breaks the schema, one line each: "path = value: expectation",
/// "path: unknown key (did you mean `x`?)", "path.key: missing (...)". Empty when valid.
/// In a config, null members count as absent ("not given").
std::vector<std::string> schema_problems(const nlohmann::json& document, SchemaId id);

/// A quick validity test for documents that equal a `base` except below some dotted paths (a
/// sweep's points: the base with each swept value set). Where every schema node from the root down
/// to a path's parent object constrains only its keys and their own values (type, properties,
/// required, additionalProperties: no oneOf, if/then, not, ...), and the base is valid, a document
/// is valid exactly when each changed subtree is valid against its part of the schema; only those
/// subtrees are validated. valid() false means "validate the whole document" (schema_problems, for
/// the message): it may well be invalid, or the shortcut does not apply (an invalid base).
class SubtreeValidator {
 public:
  SubtreeValidator(SchemaId id, const nlohmann::json& base, const std::vector<std::string>& paths);
  ~SubtreeValidator();
  SubtreeValidator(const SubtreeValidator&) = delete;
  SubtreeValidator& operator=(const SubtreeValidator&) = delete;
  bool valid(const nlohmann::json& document) const;
  /// The subtrees validated ("controller", "plant.masses"; "" is the whole document).
  std::vector<std::string> roots() const;

 private:
  struct Part;
  std::vector<std::unique_ptr<Part>> parts_;  // empty with usable_ false: the whole document
  bool usable_ = false;
  SchemaId id_;
};

/// Every key path a document may hold ("plant.masses.long_rod"), with its schema description, in
/// the schema's order; objects are listed and so are their keys (`delta-sim help keys`, the bash
/// completion of --set). The `then` of conditional parts and object alternatives are included.
std::vector<std::pair<std::string, std::string>> schema_keys(SchemaId id);

/// `document` without its null object members, recursively.
nlohmann::json without_nulls(const nlohmann::json& document);

}  // namespace delta
