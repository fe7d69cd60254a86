#include "delta/io/csv.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include <unistd.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <zlib.h>

#include "delta/io/crc32.hpp"
#include "delta/errors.hpp"
#include "delta/io/input_files.hpp"
#include "delta/io/shortest_double.hpp"

namespace delta {

namespace {

std::string trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r\n");
  return std::string(text.substr(first, last - first + 1));
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

// A header naming a column twice is ambiguous: which one holds the data?
void require_unique_columns(const std::vector<std::string>& header, const std::string& where) {
  for (std::size_t i = 0; i < header.size(); ++i) {
    for (std::size_t j = i + 1; j < header.size(); ++j) {
      if (header[i] == header[j] && !header[i].empty()) {
        throw InputError(where + ": column `" + header[i] + "` appears twice in the header (fields " +
                         std::to_string(i + 1) + " and " + std::to_string(j + 1) + ")");
      }
    }
  }
}

}  // namespace

bool CsvTable::has(const std::string& name) const {
  return std::find(names.begin(), names.end(), name) != names.end();
}

const std::vector<double>& CsvTable::column(const std::string& name) const {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw InputError(source + ": missing column `" + name + "`");
  return data[static_cast<std::size_t>(it - names.begin())];
}

std::string CsvTable::where(std::size_t row) const {
  return source + ":" + std::to_string(lines.at(row));
}

namespace {

std::string_view trim_view(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

}  // namespace

CsvRowReader::CsvRowReader(const std::filesystem::path& file, const std::vector<std::string>& required,
                           const std::vector<std::string>& optional)
    : file_(std::make_unique<std::ifstream>(open_input_file(file))), source_(file.string()) {
  lines_ = std::make_unique<TextLines>(*file_, source_);
  open(required, optional);
}

CsvRowReader::CsvRowReader(std::istream& in, std::string source, const std::vector<std::string>& required,
                           const std::vector<std::string>& optional)
    : source_(std::move(source)) {
  lines_ = std::make_unique<TextLines>(in, source_);
  open(required, optional);
}

CsvRowReader::~CsvRowReader() = default;

void CsvRowReader::open(const std::vector<std::string>& required, const std::vector<std::string>& optional) {
  std::vector<std::string> header;
  while (lines_->next(text_)) {
    if (lines_->line_number() == 1 && text_.rfind("\xEF\xBB\xBF", 0) == 0) text_.erase(0, 3);  // UTF-8 BOM
    if (trim(text_).empty()) continue;
    for (std::string_view field : split_fields(text_)) header.push_back(trim(field));
    break;
  }
  if (header.empty()) throw InputError(source_ + ": empty file (expected a header row)");
  const long header_line = lines_->line_number();
  require_unique_columns(header, source_ + ":" + std::to_string(header_line));
  fields_ = header.size();
  column_of_field_.assign(fields_, -1);
  auto locate = [&](const std::string& name) -> int {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  };
  std::string missing;
  auto take = [&](const std::string& name) {
    const int field = locate(name);
    if (field < 0) return false;
    column_of_field_[static_cast<std::size_t>(field)] = static_cast<int>(names_.size());
    names_.push_back(name);
    return true;
  };
  for (const std::string& name : required) {
    if (!take(name)) missing += (missing.empty() ? "" : ", ") + name;
  }
  if (!missing.empty()) {
    throw InputError(source_ + ":" + std::to_string(header_line) + ": missing column(s) " + missing + " in the header");
  }
  for (const std::string& name : optional) take(name);
  values_.assign(names_.size(), 0.0);
}

int CsvRowReader::index(const std::string& name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  return it == names_.end() ? -1 : static_cast<int>(it - names_.begin());
}

namespace {

// Calls field(start, stop) for each comma-separated field of a line, in order: the commas found
// 16 bytes at a time (SSE2) where the compiler has it, else by memchr.
template <class Field>
void for_each_field(std::string_view line, Field&& field) {
  const char* data = line.data();
  const std::size_t size = line.size();
  std::size_t start = 0;
#if defined(__SSE2__)
  const __m128i comma = _mm_set1_epi8(',');
  std::size_t block = 0;
  for (; block + 16 <= size; block += 16) {
    unsigned mask = static_cast<unsigned>(
        _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(data + block)), comma)));
    while (mask != 0) {
      const std::size_t at = block + static_cast<std::size_t>(__builtin_ctz(mask));
      field(start, at);
      start = at + 1;
      mask &= mask - 1;
    }
  }
  for (std::size_t at = block; at < size; ++at) {
    if (data[at] == ',') {
      field(start, at);
      start = at + 1;
    }
  }
#else
  while (const void* found = std::memchr(data + start, ',', size - start)) {
    const std::size_t at = static_cast<std::size_t>(static_cast<const char*>(found) - data);
    field(start, at);
    start = at + 1;
  }
#endif
  field(start, size);
}

}  // namespace

bool CsvRowReader::next() {
  std::string_view line;
  while (lines_->next(line)) {
    line_ = lines_->line_number();
    if (trim_view(line).empty()) continue;
    std::size_t field = 0;
    for_each_field(line, [&](std::size_t start, std::size_t stop) {
      if (field < fields_ && column_of_field_[field] >= 0) {
        const auto c = static_cast<std::size_t>(column_of_field_[field]);
        const std::string_view cell = trim_view(line.substr(start, stop - start));
        double value = 0.0;
        const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
        if (cell.empty() || ec != std::errc() || ptr != cell.data() + cell.size()) {
          throw InputError(source_ + ":" + std::to_string(line_) + ": column " + names_[c] + " = '" +
                           shown_text(std::string(cell), 40) + "': expected a number");
        }
        if (!std::isfinite(value)) {
          throw InputError(source_ + ":" + std::to_string(line_) + ": column " + names_[c] + " = " +
                           std::string(cell) + ": expected a finite number");
        }
        values_[c] = value;
      }
      ++field;
    });
    if (field != fields_) {
      throw InputError(source_ + ":" + std::to_string(line_) + ": expected " + std::to_string(fields_) +
                       " fields, got " + std::to_string(field));
    }
    return true;
  }
  return false;
}

namespace {

CsvTable read_table(CsvRowReader& reader) {
  CsvTable table;
  table.source = reader.source();
  table.names = reader.names();
  table.data.resize(table.names.size());
  while (reader.next()) {
    for (std::size_t c = 0; c < table.names.size(); ++c) table.data[c].push_back(reader.values()[c]);
    table.lines.push_back(reader.line());
  }
  return table;
}

}  // namespace

CsvTable read_csv(const std::filesystem::path& file, const std::vector<std::string>& required,
                  const std::vector<std::string>& optional) {
  CsvRowReader reader(file, required, optional);
  return read_table(reader);
}

CsvTable read_csv(std::istream& in, const std::string& source, const std::vector<std::string>& required,
                  const std::vector<std::string>& optional) {
  CsvRowReader reader(in, source, required, optional);
  return read_table(reader);
}

int CsvRecords::find(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? -1 : static_cast<int>(it - header.begin());
}

CsvRecordReader::CsvRecordReader(const std::filesystem::path& file)
    : source_(file.string()), file_(std::make_unique<std::ifstream>(open_input_file(file))),
      lines_(std::make_unique<TextLines>(*file_, source_)) {
  std::vector<std::string> fields;
  while (next_fields(fields)) {
    if (fields.size() == 1 && fields[0].empty()) continue;
    if (line_ == 1 && fields[0].rfind("\xEF\xBB\xBF", 0) == 0) fields[0].erase(0, 3);
    header_ = fields;
    require_unique_columns(header_, source_ + ":" + std::to_string(line_));
    return;
  }
  throw InputError(source_ + ": empty file (expected a header row)");
}

CsvRecordReader::~CsvRecordReader() = default;

// One record, which may span lines inside quotes (RFC 4180).
bool CsvRecordReader::next_fields(std::vector<std::string>& fields) {
  fields.clear();
  if (!lines_->next(text_)) return false;
  line_ = lines_->line_number();
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0;; ++i) {
    if (i == text_.size()) {
      if (!quoted) break;
      if (!lines_->next(text_)) throw InputError(source_ + ":" + std::to_string(line_) + ": a quoted field is not closed");
      field += '\n';
      i = static_cast<std::size_t>(-1);
      continue;
    }
    const char c = text_[i];
    if (quoted) {
      if (c == '"' && i + 1 < text_.size() && text_[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.push_back(trim(field));
      field.clear();
    } else {
      field += c;
    }
  }
  fields.push_back(trim(field));
  return true;
}

bool CsvRecordReader::next(std::vector<std::string>& fields) {
  while (next_fields(fields)) {
    if (fields.size() == 1 && fields[0].empty()) continue;
    if (fields.size() != header_.size()) {
      throw InputError(source_ + ":" + std::to_string(line_) + ": expected " + std::to_string(header_.size()) +
                       " fields, got " + std::to_string(fields.size()));
    }
    return true;
  }
  return false;
}

CsvRecords read_csv_records(const std::filesystem::path& file) {
  CsvRecordReader reader(file);
  CsvRecords records;
  records.source = reader.source();
  records.header = reader.header();
  std::vector<std::string> fields;
  while (reader.next(fields)) {
    records.rows.push_back(fields);
    records.lines.push_back(reader.line());
  }
  return records;
}

void require_increasing(const CsvTable& table, const std::string& column) {
  const std::vector<double>& values = table.column(column);
  for (std::size_t row = 1; row < values.size(); ++row) {
    if (!(values[row] > values[row - 1])) {
      std::ostringstream message;
      message.precision(10);
      message << table.where(row) << ": column " << column << " = " << values[row]
              << ": must be greater than the previous row's " << values[row - 1];
      throw InputError(message.str());
    }
  }
}

struct CsvWriter::Deflate {
  z_stream stream{};
};

CsvWriter::CsvWriter(const std::filesystem::path& file, const std::vector<std::string>& header,
                     std::string shown_as, CsvFormat format)
    : shown_as_(shown_as.empty() ? file.string() : std::move(shown_as)), format_(format) {
  if (format_.precision < 0 || format_.precision > 17) {
    throw InputError(shown_as_ + ": precision " + std::to_string(format_.precision) + ": expected 1 to 17 digits");
  }
  if (format_.gzip) {
    deflate_ = std::make_unique<Deflate>();
    // windowBits 15 + 16: a gzip header and trailer around the deflate stream.
    if (deflateInit2(&deflate_->stream, format_.gzip_level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
      throw IoError(shown_as_ + ": cannot start the gzip compressor (out of memory?)");
    }
    compressed_.resize(1 << 16);
  }
  descriptor_ = create_file_exclusively(file, shown_as_);
  digest_.crc32 = 0;  // the CRC-32 of nothing
  buffer_.resize(kBufferBytes);
  std::string line;
  for (std::size_t i = 0; i < header.size(); ++i) {
    line += header[i];
    line += (i + 1 < header.size()) ? ',' : '\n';
  }
  if (line.size() > buffer_.size()) buffer_.resize(line.size());
  std::copy(line.begin(), line.end(), buffer_.begin());
  used_ = line.size();
}

CsvWriter::~CsvWriter() {
  if (deflate_) deflateEnd(&deflate_->stream);
  if (descriptor_ >= 0) ::close(descriptor_);  // an abandoned file; its folder is not committed
}

void CsvWriter::write_row(const double* values, std::size_t count) {
  // Straight into the buffer: at most 25 characters and a separator per number, and room for the
  // scratch bytes write_shortest may leave past the last one.
  constexpr std::size_t kMaxField = 26;
  const std::size_t room = count * kMaxField + static_cast<std::size_t>(kShortestDoubleScratch);
  if (buffer_.size() - used_ < room) {
    flush_buffer();
    if (buffer_.size() < room) buffer_.resize(room);
  }
  char* out = buffer_.data() + used_;
  char* const end = buffer_.data() + buffer_.size();
  for (std::size_t i = 0; i < count; ++i) {
    if (std::isnan(values[i])) {  // undefined: an empty cell, as in every CSV delta-sim writes
      *out++ = ',';
      continue;
    }
    out = format_.precision == 0
              ? write_shortest(out, values[i])
              : std::to_chars(out, end, values[i], std::chars_format::general, format_.precision).ptr;
    *out++ = ',';
  }
  if (count == 0) *out++ = ',';
  out[-1] = '\n';
  used_ = static_cast<std::size_t>(out - buffer_.data());
  ++rows_;
}

void CsvWriter::write_out(const char* data, std::size_t size) {
  digest_.crc32 = crc32_update(digest_.crc32, data, size);
  digest_.bytes += size;
  write_all(descriptor_, data, size, shown_as_);
}

void CsvWriter::flush_buffer(bool finish) {
  if (!deflate_) {
    if (used_ > 0) write_out(buffer_.data(), used_);
    used_ = 0;
    return;
  }
  z_stream& stream = deflate_->stream;
  stream.next_in = reinterpret_cast<Bytef*>(buffer_.data());
  stream.avail_in = static_cast<uInt>(used_);
  int status = Z_OK;
  do {  // until deflate has taken all the input (and, finishing, written the trailer)
    stream.next_out = reinterpret_cast<Bytef*>(compressed_.data());
    stream.avail_out = static_cast<uInt>(compressed_.size());
    status = deflate(&stream, finish ? Z_FINISH : Z_NO_FLUSH);
    if (status == Z_STREAM_ERROR) throw IoError(shown_as_ + ": gzip compression failed");
    write_out(compressed_.data(), compressed_.size() - stream.avail_out);
  } while (finish ? status != Z_STREAM_END : stream.avail_out == 0);
  used_ = 0;
}

FileDigest CsvWriter::close() {
  if (descriptor_ < 0) return digest_;
  flush_buffer(/*finish=*/true);
  const int descriptor = descriptor_;
  descriptor_ = -1;
  if (::close(descriptor) != 0) throw IoError(system_reason(shown_as_ + ": cannot write", errno));
  return digest_;
}

}  // namespace delta
