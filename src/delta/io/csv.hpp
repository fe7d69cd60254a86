#pragma once
// CSV input (header-named numeric columns, any order, extra columns ignored) and output
// (streamed, with its CRC-32, to a new file).
#include <cstdio>
#include <filesystem>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "delta/io/output_files.hpp"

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

class TextLines;

/// Rows of numbers from a CSV file with a header row, one at a time (a log of any length in
/// constant memory): the `required` columns (InputError naming the missing ones) and whichever
/// `optional` columns exist, in that order. Every cell read must be a finite number
/// ("file:line: column tau2 = x: ..."); blank lines are skipped; a row with the wrong number of
/// fields is an error. gzip input is inflated on the fly (TextLines).
class CsvRowReader {
 public:
  CsvRowReader(const std::filesystem::path& file, const std::vector<std::string>& required,
               const std::vector<std::string>& optional = {});
  CsvRowReader(std::istream& in, std::string source, const std::vector<std::string>& required,
               const std::vector<std::string>& optional = {});
  ~CsvRowReader();
  CsvRowReader(const CsvRowReader&) = delete;
  CsvRowReader& operator=(const CsvRowReader&) = delete;

  const std::string& source() const { return source_; }
  /// The columns read, in the order asked (the optional ones that exist after the required).
  const std::vector<std::string>& names() const { return names_; }
  /// Index of a column in names(), or -1.
  int index(const std::string& name) const;
  /// Reads the next data row; false at the end of the file.
  bool next();
  /// The last row's numbers, in names() order, and its line in the file (1-based).
  const double* values() const { return values_.data(); }
  long line() const { return line_; }

 private:
  void open(const std::vector<std::string>& required, const std::vector<std::string>& optional);
  std::unique_ptr<std::ifstream> file_;  // when opened by name
  std::string source_;
  std::unique_ptr<TextLines> lines_;
  std::vector<std::string> names_;
  std::vector<int> column_of_field_;  // for each field of a row: its index in names_, or -1
  std::size_t fields_ = 0;            // fields in the header
  std::string text_;                  // the current line
  std::vector<double> values_;
  long line_ = 0;
};

/// Reads the `required` columns (InputError naming the missing ones) and whichever `optional`
/// columns exist. Every cell read must be a finite number ("file:line: column tau2 = x: ...").
/// Blank lines are skipped; a row with the wrong number of fields is an error.
CsvTable read_csv(const std::filesystem::path& file, const std::vector<std::string>& required,
                  const std::vector<std::string>& optional = {});
/// The same from a stream; `source` names it in messages.
CsvTable read_csv(std::istream& in, const std::string& source, const std::vector<std::string>& required,
                  const std::vector<std::string>& optional = {});

/// Text fields of a CSV file with a header row (RFC 4180 quoting: "a ""b""", a quoted field may
/// hold commas and line breaks), for tables that are not all numbers (a sweep's results.csv).
struct CsvRecords {
  std::string source;                         // file name, for messages
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // each as wide as the header
  std::vector<long> lines;                     // file line on which each row starts

  /// Index of a header column, or -1.
  int find(const std::string& name) const;
};
/// InputError naming file:line for an unterminated quote or a row of the wrong width.
CsvRecords read_csv_records(const std::filesystem::path& file);

/// The same records one at a time, in constant memory (a sweep's results.csv of a million rows).
class CsvRecordReader {
 public:
  /// Opens the file and reads its header; InputError for an empty file or repeated columns.
  explicit CsvRecordReader(const std::filesystem::path& file);
  ~CsvRecordReader();
  CsvRecordReader(const CsvRecordReader&) = delete;
  CsvRecordReader& operator=(const CsvRecordReader&) = delete;

  const std::string& source() const { return source_; }
  const std::vector<std::string>& header() const { return header_; }
  /// The next record (as wide as the header; blank lines skipped); false at the end of the file.
  bool next(std::vector<std::string>& fields);
  /// The file line on which the last record starts.
  long line() const { return line_; }

 private:
  bool next_fields(std::vector<std::string>& fields);
  std::string source_;
  std::unique_ptr<std::ifstream> file_;
  std::unique_ptr<TextLines> lines_;
  std::vector<std::string> header_;
  std::string text_;
  long line_ = 0;
};

/// Throws InputError unless the column is strictly increasing, naming the first bad line.
void require_increasing(const CsvTable& table, const std::string& column);

/// How a CsvWriter writes numbers and bytes.
struct CsvFormat {
  int precision = 0;  // significant digits (1..17); 0: the shortest text that reads back exactly
  bool gzip = false;  // compress (gzip, what `gzip -d` and zcat read); TextLines reads it back
  int gzip_level = 1; // zlib's level when gzip (1 fastest .. 9 smallest)
};

/// Streams rows of numbers to a new file, created exclusively (never through a symlink), with
/// a running CRC-32 of the bytes written (compressed, if gzip) so the file's digest is known when
/// it is closed. Failures are IoError naming `shown_as` (the name the user knows; default the
/// file) and the reason.
class CsvWriter {
 public:
  CsvWriter(const std::filesystem::path& file, const std::vector<std::string>& header,
            std::string shown_as = {}, CsvFormat format = {});
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  /// Appends one row of `count` numbers.
  void write_row(const double* values, std::size_t count);
  /// Flushes and closes; the bytes and CRC-32 of the file written.
  FileDigest close();
  long rows() const { return rows_; }

 private:
  void flush_buffer(bool finish = false);
  void write_out(const char* data, std::size_t size);
  std::string shown_as_;
  CsvFormat format_;
  int descriptor_ = -1;
  static constexpr std::size_t kBufferBytes = 1 << 17;  // one write (or deflate call) per 128 KiB
  std::vector<char> buffer_;  // text not yet written (or compressed): the first used_ bytes
  std::size_t used_ = 0;
  std::string compressed_;  // gzip: deflate's output buffer
  struct Deflate;           // zlib's stream, when gzip
  std::unique_ptr<Deflate> deflate_;
  long rows_ = 0;
  FileDigest digest_;
};

}  // namespace delta
