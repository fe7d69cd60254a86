#pragma once
// Reading what a user hands in, safely: only regular files (a folder, a FIFO or a device such as
// /dev/zero is refused before it is opened, so nothing blocks or reads forever), text files capped
// in size, text read line by line with a cap on a line's length, and binary data (a NUL byte) or
// a read error reported with the line, never taken for the end of the file. Text lines may come
// gzip-compressed (log.csv.gz): TextLines recognises gzip by its first bytes and inflates it.
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <istream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace delta {

/// Largest JSON file read (a config, a sweep, a report): far above any real one [bytes].
inline constexpr std::size_t kMaxJsonFileBytes = std::size_t{64} << 20;
/// Longest line of a CSV file [bytes]; a log's rows are a few hundred.
inline constexpr std::size_t kMaxCsvLineBytes = std::size_t{1} << 20;

/// InputError "FILE: no such file", "FILE: is a folder, expected a file", "FILE: is a FIFO (or a
/// device), expected a regular file" unless `file` is a regular file (symlinks followed).
void require_regular_file(const std::filesystem::path& file);

/// Opens a regular file for reading (binary); InputError naming the file and the reason.
std::ifstream open_input_file(const std::filesystem::path& file);

/// How messages name an input: its path, or "standard input" for `-`.
std::string input_name(const std::filesystem::path& file);

/// The whole of a regular file of at most `max_bytes`; InputError when larger, naming the cap.
/// The name `-` is standard input (a config piped in): read once, the same text on each call.
std::string read_text_file(const std::filesystem::path& file, std::size_t max_bytes = kMaxJsonFileBytes);

/// Lines of a text stream, without their '\n' (a trailing '\r' is kept for the caller to trim).
/// A stream that starts with gzip's magic bytes (1f 8b) is decompressed on the fly (one gzip
/// member or several, as `cat a.gz b.gz` makes), and line numbers count decompressed lines.
class TextLines {
 public:
  TextLines(std::istream& in, std::string source, std::size_t max_line_bytes = kMaxCsvLineBytes);
  ~TextLines();
  TextLines(const TextLines&) = delete;
  TextLines& operator=(const TextLines&) = delete;
  /// The next line; false at the end of the file. InputError "SOURCE:LINE: ..." for a NUL byte
  /// (binary data), a line longer than the cap, a read error, or gzip data that is corrupt or
  /// ends early (a truncated file).
  bool next(std::string& line);
  /// The same without a copy where it can: `line` views the reader's buffer, valid until the
  /// next call.
  bool next(std::string_view& line);
  /// 1-based number of the line last returned.
  long line_number() const { return line_number_; }
  const std::string& source() const { return source_; }

 private:
  bool refill();  // reads the next chunk; false at the end of the file
  std::size_t read_raw(char* data, std::size_t size);  // from the stream; sets raw_ended_
  bool inflate_chunk();  // gzip: decompresses into chunk_; false at the end of the data
  std::string where() const;  // "SOURCE:LINE" of the line being read
  std::istream& in_;
  std::string source_;
  std::size_t max_line_bytes_;
  std::vector<char> chunk_;      // what was read and not yet returned: [position_, filled_)
  std::size_t position_ = 0, filled_ = 0;
  bool ended_ = false;
  bool started_ = false;    // the first bytes have been read (and looked at for gzip's magic)
  bool raw_ended_ = false;  // the stream has no more bytes
  struct Inflate;           // zlib's stream and its compressed input, for gzip
  std::unique_ptr<Inflate> inflate_;
  long line_number_ = 0;
  std::string joined_;  // a line that spans two chunks, for next(std::string_view&)
};

}  // namespace delta
