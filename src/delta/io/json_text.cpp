// JSON as people write it (json_text.hpp).
#include "delta/io/json_text.hpp"

#include <algorithm>
#include <cctype>

#include "delta/errors.hpp"

namespace delta {

namespace {

// "L:C" of byte `at` in `text` (both from 1).
std::string position(const std::string& text, std::size_t at) {
  const auto begin = text.begin();
  const auto end = begin + static_cast<long>(std::min(at, text.size()));
  const long line = 1 + std::count(begin, end, '\n');
  const std::size_t line_start = text.rfind('\n', at == 0 ? 0 : at - 1);
  const std::size_t column = line_start == std::string::npos || at == 0 ? at + 1 : at - line_start;
  return std::to_string(line) + ":" + std::to_string(column);
}

}  // namespace

std::string strip_json_extras(const std::string& text, const std::string& source) {
  std::string out = text;
  std::size_t pending_comma = std::string::npos;  // a comma not yet followed by a token
  std::size_t i = 0;
  while (i < out.size()) {
    const char c = out[i];
    if (c == '"') {  // a string: skip it whole, escapes included
      pending_comma = std::string::npos;
      for (++i; i < out.size() && out[i] != '"'; ++i) {
        if (out[i] == '\\') ++i;
      }
      ++i;
    } else if (c == '/' && i + 1 < out.size() && out[i + 1] == '/') {
      for (; i < out.size() && out[i] != '\n'; ++i) out[i] = ' ';
    } else if (c == '/' && i + 1 < out.size() && out[i + 1] == '*') {
      const std::size_t close = out.find("*/", i + 2);
      if (close == std::string::npos) {
        throw InputError(source + ":" + position(text, i) + ": a `/*` comment that is never closed with `*/`");
      }
      for (; i < close + 2; ++i) {
        if (out[i] != '\n') out[i] = ' ';
      }
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else {
      if ((c == '}' || c == ']') && pending_comma != std::string::npos) out[pending_comma] = ' ';
      pending_comma = c == ',' ? i : std::string::npos;
      ++i;
    }
  }
  return out;
}

std::string describe_json_syntax_error(const std::string& parser_message) {
  std::string place;
  const std::size_t at = parser_message.find("at line ");
  const std::size_t column = parser_message.find(", column ");
  if (at != std::string::npos && column != std::string::npos) {
    const std::size_t colon = parser_message.find(':', column);
    place = "at line " + parser_message.substr(at + 8, column - at - 8) + ", column " +
            parser_message.substr(column + 9, colon == std::string::npos ? std::string::npos : colon - column - 9) + ": ";
  }
  const auto has = [&](const char* piece) { return parser_message.find(piece) != std::string::npos; };
  const std::size_t last_read = parser_message.find("last read: '");
  std::string read;
  if (last_read != std::string::npos) {
    std::size_t close = parser_message.find("';", last_read + 12);
    if (close == std::string::npos) close = parser_message.rfind('\'');  // the message's end
    read = parser_message.substr(last_read + 12, close > last_read + 12 ? close - last_read - 12 : 0);
  }
  std::string words;
  if (has("; expected end of input")) {
    words = "more text after the JSON document's last `}`";
  } else if (has("unexpected end of input")) {
    words = "the file ends inside the JSON (a `{`, `[` or `\"` is never closed)";
  } else if (has("control character")) {
    words = "a line break or tab inside a string (write it as \\n or \\t, or close the string's quotes)";
  } else if (has("invalid literal") && !read.empty() && read.back() == '\'') {
    words = "single quotes: JSON strings and keys take double quotes (\"kp\", not 'kp')";
  } else if (has("invalid literal") || has("invalid number")) {
    words = "a value that is not JSON (expected a number such as 0.5 or -2e-3, a \"string\", true, false, null, [...] "
            "or {...})";
  } else if (has("while parsing object key")) {
    words = "expected a key in double quotes (\"kp\": ...) or the `}` that ends the object";
  } else if (has("while parsing object separator")) {
    words = "expected `:` between a key and its value";
  } else if (has("while parsing object -") && has("expected '}'")) {
    words = "expected `,` before the next key, or `}` to end the object";
  } else if (has("while parsing array") && has("expected ']'")) {
    words = "expected `,` before the next element, or `]` to end the array";
  } else if (has("while parsing value")) {
    words = "expected a value (a number, a \"string\", true, false, null, [...] or {...})";
  } else {
    words = parser_message.substr(parser_message.find(": ") == std::string::npos ? 0 : parser_message.find(": ") + 2);
  }
  return place + words;
}

}  // namespace delta
