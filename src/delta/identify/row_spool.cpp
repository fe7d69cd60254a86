#include "delta/identify/row_spool.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <new>
#include <utility>

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include "delta/errors.hpp"

namespace delta {

namespace {

// An unlinked file in $TMPDIR (else /tmp), or -1.
int open_temporary_file() {
  const char* directory = std::getenv("TMPDIR");
  std::string pattern = std::string(directory && *directory ? directory : "/tmp") + "/delta-sim-spool-XXXXXX";
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  const int descriptor = ::mkstemp(name.data());
  if (descriptor >= 0) ::unlink(name.data());
  return descriptor;
}

constexpr std::size_t kHugePage = std::size_t{2} << 20;

}  // namespace

// kMemoryBytes aligned to a huge page and advised to use them: first touching 16 MB in 4 KiB
// pages costs thousands of page faults, which on a virtual machine is a good part of a run.
struct RowSpool::Memory {
  double* data;
  Memory() : data(static_cast<double*>(::operator new(kMemoryBytes, std::align_val_t{kHugePage}))) {
#ifdef MADV_HUGEPAGE
    ::madvise(data, kMemoryBytes, MADV_HUGEPAGE);
#endif
  }
  ~Memory() { ::operator delete(data, std::align_val_t{kHugePage}); }
  Memory(const Memory&) = delete;
  Memory& operator=(const Memory&) = delete;
};

RowSpool::RowSpool(int width, std::string name) : width_(width), name_(std::move(name)), memory_(std::make_unique<Memory>()) {}

RowSpool::~RowSpool() {
  if (descriptor_ >= 0) ::close(descriptor_);
}

RowSpool::RowSpool(RowSpool&& other) noexcept
    : width_(other.width_), name_(std::move(other.name_)), memory_(std::move(other.memory_)), used_(other.used_),
      overflow_(std::move(other.overflow_)), rows_(other.rows_), rows_on_disk_(other.rows_on_disk_),
      descriptor_(std::exchange(other.descriptor_, -1)), memory_only_(other.memory_only_) {}

RowSpool& RowSpool::operator=(RowSpool&& other) noexcept {
  if (this != &other) {
    if (descriptor_ >= 0) ::close(descriptor_);
    width_ = other.width_;
    name_ = std::move(other.name_);
    memory_ = std::move(other.memory_);
    used_ = other.used_;
    overflow_ = std::move(other.overflow_);
    rows_ = other.rows_;
    rows_on_disk_ = other.rows_on_disk_;
    descriptor_ = std::exchange(other.descriptor_, -1);
    memory_only_ = other.memory_only_;
  }
  return *this;
}

void RowSpool::append(const double* row) {
  const auto width = static_cast<std::size_t>(width_);
  if (memory_only_) {
    overflow_.insert(overflow_.end(), row, row + width);
  } else {
    if (used_ + width > kMemoryBytes / sizeof(double)) spill();
    if (memory_only_) {
      overflow_.insert(overflow_.end(), row, row + width);
    } else {
      std::copy(row, row + width, memory_->data + used_);
      used_ += width;
    }
  }
  ++rows_;
}

void RowSpool::spill() {
  if (descriptor_ < 0) {
    descriptor_ = open_temporary_file();
    if (descriptor_ < 0) {
      memory_only_ = true;  // no temporary file: the spool grows in memory instead
      return;
    }
  }
  const char* data = reinterpret_cast<const char*>(memory_->data);
  std::size_t left = used_ * sizeof(double);
  while (left > 0) {
    const ssize_t written = ::write(descriptor_, data, left);
    if (written < 0 && errno == EINTR) continue;
    if (written <= 0) {
      throw IoError(name_ + ": cannot write the samples' temporary copy (in $TMPDIR or /tmp): " +
                    std::strerror(errno));
    }
    data += written;
    left -= static_cast<std::size_t>(written);
  }
  rows_on_disk_ += static_cast<long>(used_) / width_;
  used_ = 0;
}

void RowSpool::read(const std::function<void(const double* rows, long count)>& visit) const {
  if (rows_on_disk_ > 0) {
    const long block_rows = std::max<long>(1, static_cast<long>((std::size_t{1} << 20) / sizeof(double)) / width_);
    std::vector<double> block(static_cast<std::size_t>(block_rows * width_));
    for (long first = 0; first < rows_on_disk_; first += block_rows) {
      const long count = std::min(block_rows, rows_on_disk_ - first);
      char* data = reinterpret_cast<char*>(block.data());
      std::size_t left = static_cast<std::size_t>(count * width_) * sizeof(double);
      off_t offset = static_cast<off_t>(first * width_) * static_cast<off_t>(sizeof(double));
      while (left > 0) {
        const ssize_t got = ::pread(descriptor_, data, left, offset);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) {
          throw IoError(name_ + ": cannot read back the samples' temporary copy: " +
                        (got < 0 ? std::string(std::strerror(errno)) : std::string("the file is shorter than written")));
        }
        data += got;
        left -= static_cast<std::size_t>(got);
        offset += got;
      }
      visit(block.data(), count);
    }
  }
  if (used_ > 0) visit(memory_->data, static_cast<long>(used_) / width_);
  if (!overflow_.empty()) visit(overflow_.data(), static_cast<long>(overflow_.size()) / width_);
}

}  // namespace delta
