#pragma once
// Text from inputs on its way into another language: the one place that makes it safe. Every
// string a file or an option gave (a name, a label, a path) that is written into a gnuplot script
// or an XML file goes through here (gnuplot_string in gnuplot.hpp is built on visible_text).
#include <cstddef>
#include <string>

namespace delta {

/// The length of the valid UTF-8 sequence at the start of `text` (at most `size` bytes): 1 for
/// ASCII, 2 to 4 for a well-formed multi-byte character, 0 for a byte that starts none (a stray
/// continuation byte, an overlong form, a surrogate, beyond U+10FFFF). C1 control characters
/// (U+0080..U+009F) count as invalid too.
std::size_t utf8_sequence_length(const unsigned char* text, std::size_t size);

/// `text` with nothing that could end a line, move a terminal's cursor or break an encoding: a
/// newline becomes the two characters \n, a tab \t, every other control character (U+0000..U+001F,
/// U+007F, U+0080..U+009F) \xHH, and bytes that are not UTF-8 U+FFFD. Printable text (any script)
/// passes unchanged.
std::string visible_text(const std::string& text);

/// visible_text made fit for an XML comment: no "--" anywhere (a space goes between two hyphens)
/// and no hyphen at the end, so `-->` cannot close the comment early.
std::string xml_comment_text(const std::string& text);

/// visible_text with & < > " ' as character references: fit for a double- or single-quoted XML
/// attribute value and for element text.
std::string xml_attribute_value(const std::string& text);

}  // namespace delta
