#pragma once
// The JSON Schemas of schemas/ (compiled into the program) and validation against them with
// valijson. The schemas are the contract: config.schema.json lists every key the loader
// accepts; summary and identify-report describe what delta-sim writes.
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

/// Every key path a document may hold ("plant.masses.long_rod"), with its schema description, in
/// the schema's order; objects are listed and so are their keys (`delta-sim help keys`, the bash
/// completion of --set). The `then` of conditional parts and object alternatives are included.
std::vector<std::pair<std::string, std::string>> schema_keys(SchemaId id);

/// `document` without its null object members, recursively.
nlohmann::json without_nulls(const nlohmann::json& document);

}  // namespace delta
