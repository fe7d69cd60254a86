#include "delta/io/input_files.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <algorithm>
#include <cstring>
#include <iostream>

#include <zlib.h>

#include "delta/errors.hpp"
#include "delta/io/output_files.hpp"

namespace delta {

namespace fs = std::filesystem;

void require_regular_file(const fs::path& file) {
  struct stat info {};
  if (stat(file.c_str(), &info) != 0) throw InputError(system_reason(file.string() + ": cannot open file for reading", errno));
  if (S_ISDIR(info.st_mode)) throw InputError(file.string() + ": is a folder, expected a file");
  if (S_ISFIFO(info.st_mode)) throw InputError(file.string() + ": is a FIFO (a named pipe), expected a regular file");
  if (S_ISCHR(info.st_mode) || S_ISBLK(info.st_mode)) throw InputError(file.string() + ": is a device, expected a regular file");
  if (!S_ISREG(info.st_mode)) throw InputError(file.string() + ": is not a regular file");
}

std::ifstream open_input_file(const fs::path& file) {
  require_regular_file(file);
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(system_reason(file.string() + ": cannot open file for reading", errno));
  return in;
}

namespace {

// Up to `max_bytes` of `in`, named `source` in messages.
std::string read_all(std::istream& in, const std::string& source, std::size_t max_bytes) {
  std::string text;
  char chunk[65536];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) {
      throw InputError(source + ": larger than " + std::to_string(max_bytes >> 20) +
                       " MiB, which no delta-sim JSON file is (is it the right file?)");
    }
  }
  if (in.bad()) throw InputError(system_reason(source + ": cannot read", errno));
  return text;
}

}  // namespace

std::string input_name(const fs::path& file) { return file == "-" ? std::string("standard input") : file.string(); }

std::string read_text_file(const fs::path& file, std::size_t max_bytes) {
  if (file == "-") {  // standard input, read once: later calls see the same text
    static const std::string text = read_all(std::cin, input_name(file), max_bytes);
    return text;
  }
  std::ifstream in = open_input_file(file);
  return read_all(in, file.string(), max_bytes);
}

struct TextLines::Inflate {
  z_stream stream{};
  std::vector<char> input = std::vector<char>(std::size_t{1} << 16);
};

TextLines::TextLines(std::istream& in, std::string source, std::size_t max_line_bytes)
    : in_(in), source_(std::move(source)), max_line_bytes_(max_line_bytes), chunk_(std::size_t{1} << 16) {}

TextLines::~TextLines() {
  if (inflate_) inflateEnd(&inflate_->stream);
}

std::string TextLines::where() const { return source_ + ":" + std::to_string(line_number_ + 1); }

std::size_t TextLines::read_raw(char* data, std::size_t size) {
  if (raw_ended_) return 0;
  in_.read(data, static_cast<std::streamsize>(size));
  if (in_.bad()) throw InputError(system_reason(where() + ": cannot read", errno));
  const auto got = static_cast<std::size_t>(in_.gcount());
  if (got < size) raw_ended_ = true;  // end of file (read() set eofbit and failbit)
  return got;
}

bool TextLines::refill() {
  if (ended_) return false;
  position_ = 0;
  if (!started_) {
    started_ = true;
    filled_ = read_raw(chunk_.data(), chunk_.size());
    if (filled_ >= 2 && static_cast<unsigned char>(chunk_[0]) == 0x1f && static_cast<unsigned char>(chunk_[1]) == 0x8b) {
      inflate_ = std::make_unique<Inflate>();
      if (inflateInit2(&inflate_->stream, 15 + 16) != Z_OK) {  // 15 + 16: gzip wrapping only
        inflate_.reset();
        throw InputError(source_ + ": cannot start the gzip decompressor (out of memory?)");
      }
      std::copy(chunk_.begin(), chunk_.begin() + static_cast<std::ptrdiff_t>(filled_), inflate_->input.begin());
      inflate_->stream.next_in = reinterpret_cast<Bytef*>(inflate_->input.data());
      inflate_->stream.avail_in = static_cast<uInt>(filled_);
      filled_ = 0;
    }
  } else if (!inflate_) {
    filled_ = read_raw(chunk_.data(), chunk_.size());
  }
  if (inflate_) return inflate_chunk();
  if (filled_ == 0) ended_ = true;
  return filled_ > 0;
}

bool TextLines::inflate_chunk() {
  z_stream& stream = inflate_->stream;
  filled_ = 0;
  while (filled_ == 0) {
    if (stream.avail_in == 0) {
      stream.next_in = reinterpret_cast<Bytef*>(inflate_->input.data());
      stream.avail_in = static_cast<uInt>(read_raw(inflate_->input.data(), inflate_->input.size()));
    }
    stream.next_out = reinterpret_cast<Bytef*>(chunk_.data());
    stream.avail_out = static_cast<uInt>(chunk_.size());
    const uInt had_input = stream.avail_in;
    const int status = inflate(&stream, Z_NO_FLUSH);
    filled_ = chunk_.size() - stream.avail_out;
    if (status == Z_STREAM_END) {
      // The end of one gzip member: another may follow (concatenated files).
      if (stream.avail_in == 0 && raw_ended_) {
        ended_ = true;
        return filled_ > 0;
      }
      inflateReset(&stream);
      continue;
    }
    if (status == Z_DATA_ERROR || status == Z_NEED_DICT || status == Z_MEM_ERROR || status == Z_STREAM_ERROR) {
      const std::string reason = stream.msg ? stream.msg : "invalid data";
      // The trailer's checks cover the whole member: no one line is to blame.
      if (reason == "incorrect data check" || reason == "incorrect length check") {
        throw InputError(source_ + ": corrupt gzip data (" + reason + ": the file is damaged)");
      }
      throw InputError(where() + ": corrupt gzip data (" + reason + ")");
    }
    if (filled_ == 0 && had_input == 0 && raw_ended_) {
      throw InputError(where() + ": the gzip data ends early (a truncated file?)");
    }
  }
  return true;
}

bool TextLines::next(std::string& line) {
  line.clear();
  bool any = false;
  while (position_ < filled_ || refill()) {
    any = true;
    const char* start = chunk_.data() + position_;
    const std::size_t available = filled_ - position_;
    const char* newline = static_cast<const char*>(std::memchr(start, '\n', available));
    const std::size_t length = newline ? static_cast<std::size_t>(newline - start) : available;
    if (std::memchr(start, '\0', length) != nullptr) throw InputError(where() + ": a NUL byte (binary data, not CSV text)");
    if (line.size() + length > max_line_bytes_) {
      throw InputError(where() + ": a line longer than " + std::to_string(max_line_bytes_ >> 10) +
                       " KiB (binary data, or not a CSV file?)");
    }
    line.append(start, length);
    position_ += length + (newline ? 1 : 0);
    if (newline) break;
  }
  if (!any) return false;
  ++line_number_;
  return true;
}

bool TextLines::next(std::string_view& line) {
  if (position_ < filled_) {
    const char* start = chunk_.data() + position_;
    const std::size_t available = filled_ - position_;
    if (const char* newline = static_cast<const char*>(std::memchr(start, '\n', available))) {
      const auto length = static_cast<std::size_t>(newline - start);
      if (length <= max_line_bytes_ && std::memchr(start, '\0', length) == nullptr) {
        position_ += length + 1;
        ++line_number_;
        line = std::string_view(start, length);
        return true;
      }
    }
  }
  // A line across chunks, or one to report: the copying reader.
  if (!next(joined_)) return false;
  line = joined_;
  return true;
}

}  // namespace delta
