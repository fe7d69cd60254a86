#pragma once
// CSV input (header-named numeric columns, any order, extra columns ignored) and output
// (streamed to a temporary name, renamed into place when complete).
#include <cstdio>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace delta {

/// Numeric columns read from a CSV file with a header row.
struct CsvTable {
  std::string source;                     // file name, for messages
  std::vector<std::string> names;         // the columns read, in the order asked
  std::vector<std::vector<double>> data;  // data[c][row]
  std::vector<long> lines;                // file line number of each row (1-based)

  std::size_t rows() const { return lines.size(); }
  bool has(const std::string& name) const;
  /// Throws InputError if the column was not read.
  const std::vector<double>& column(const std::string& name) const;
  /// "file:line" of a row, for messages.
  std::string where(std::size_t row) const;
};

/// Reads the `required` columns (InputError naming the missing ones) and whichever `optional`
/// columns exist. Every cell read must be a finite number ("file:line: column tau2 = x: ...").
/// Blank lines are skipped; a row with the wrong number of fields is an error.
CsvTable read_csv(const std::filesystem::path& file, const std::vector<std::string>& required,
                  const std::vector<std::string>& optional = {});
/// The same from a stream; `source` names it in messages.
CsvTable read_csv(std::istream& in, const std::string& source, const std::vector<std::string>& required,
                  const std::vector<std::string>& optional = {});

/// Throws InputError unless the column is strictly increasing, naming the first bad line.
void require_increasing(const CsvTable& table, const std::string& column);

/// Writes `content` to `file` through a temporary file and a rename, so readers see the old
/// file or the complete new one. Throws InputError when the file cannot be written.
void write_file_atomically(const std::filesystem::path& file, const std::string& content);

/// Streams rows of numbers to `file` via `file.tmp`; commit() renames it into place.
class CsvWriter {
 public:
  CsvWriter(const std::filesystem::path& file, const std::vector<std::string>& header);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  /// Appends one row of `count` numbers (shortest round-trip form).
  void write_row(const double* values, std::size_t count);
  /// Flushes, closes and renames the temporary file to its final name.
  void commit();

 private:
  void flush_buffer();
  std::filesystem::path file_, temporary_;
  std::FILE* handle_ = nullptr;
  std::string buffer_;
};

}  // namespace delta
