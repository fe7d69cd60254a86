#pragma once
// JSON as people write it (docs/formats.md, "JSON inputs"): configs and sweep files may hold
// comments and trailing commas (JSONC, as editors such as VS Code write it), and a syntax error is
// said in words with its line and column.
#include <string>

namespace delta {

/// `text` with its JSONC extras blanked so that a strict JSON parser reads it: `// ...` to the end
/// of the line and `/* ... */` become spaces (line breaks kept), and so does a comma whose next
/// token is `}` or `]`. Every other byte, strings included, stays where it was, so a parser's line
/// and column still point into the file as written. InputError "SOURCE:L:C: ..." for a `/*` that
/// is never closed.
std::string strip_json_extras(const std::string& text, const std::string& source);

/// nlohmann_json's parse-error text ("parse error at line 3, column 1: syntax error while parsing
/// object - unexpected '}'; expected string literal") as "at line L, column C: WHAT IS WRONG, in
/// words". Text it does not recognise is kept, minus the parser's internals.
std::string describe_json_syntax_error(const std::string& parser_message);

}  // namespace delta
