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
    : in_(in), source_(std::move(source)), buffer_(max_line_bytes + 2) {}

bool TextLines::next(std::string& line) {
  if (in_.eof()) return false;
  in_.getline(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  const auto count = static_cast<std::size_t>(in_.gcount());
  const std::string where = source_ + ":" + std::to_string(line_number_ + 1);
  if (in_.bad()) throw InputError(system_reason(where + ": cannot read", errno));
  const bool too_long = in_.fail() && !in_.eof();
  if (count == 0 && in_.eof()) return false;
  // The delimiter counts in gcount() when it was read, i.e. unless the file ended first (or the
  // line was cut at the cap).
  const std::size_t length = in_.eof() || too_long ? count : count - 1;
  if (std::memchr(buffer_.data(), '\0', length) != nullptr) {
    throw InputError(where + ": a NUL byte (binary data, not CSV text)");
  }
  if (too_long) {
    throw InputError(where + ": a line longer than " + std::to_string((buffer_.size() - 2) >> 10) +
                     " KiB (binary data, or not a CSV file?)");
  }
  in_.clear(in_.rdstate() & std::ios::eofbit);
  line.assign(buffer_.data(), length);
  ++line_number_;
  return true;
}

}  // namespace delta
