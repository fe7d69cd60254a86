#include "delta/input_files.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>

#include "delta/errors.hpp"
#include "delta/output_files.hpp"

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

std::string read_text_file(const fs::path& file, std::size_t max_bytes) {
  std::ifstream in = open_input_file(file);
  std::string text;
  char chunk[65536];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) {
      throw InputError(file.string() + ": larger than " + std::to_string(max_bytes >> 20) +
                       " MiB, which no delta-sim JSON file is (is it the right file?)");
    }
  }
  if (in.bad()) throw InputError(system_reason(file.string() + ": cannot read", errno));
  return text;
}

TextLines::TextLines(std::istream& in, std::string source, std::size_t max_line_bytes)
    : in_(in), source_(std::move(source)), max_line_bytes_(max_line_bytes), chunk_(std::size_t{1} << 16) {}

bool TextLines::refill() {
  if (ended_) return false;
  in_.read(chunk_.data(), static_cast<std::streamsize>(chunk_.size()));
  if (in_.bad()) throw InputError(system_reason(source_ + ":" + std::to_string(line_number_ + 1) + ": cannot read", errno));
  position_ = 0;
  filled_ = static_cast<std::size_t>(in_.gcount());
  if (filled_ < chunk_.size()) ended_ = true;  // end of file (read() set eofbit and failbit)
  return filled_ > 0;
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
    auto where = [&] { return source_ + ":" + std::to_string(line_number_ + 1); };  // only on an error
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

}  // namespace delta
