#pragma once
// Rows of numbers written once and read back in order as often as needed, in bounded memory: the
// first few MB stay in memory, the rest go to an unlinked temporary file in $TMPDIR (else /tmp),
// which the system deletes when the spool is closed or the process ends. Identification keeps a
// log's numbers here so that its passes over the samples parse the text only once.
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace delta {

class RowSpool {
 public:
  /// Rows of `width` numbers; `name` (the log) for messages.
  RowSpool(int width, std::string name);
  ~RowSpool();
  RowSpool(RowSpool&& other) noexcept;
  RowSpool& operator=(RowSpool&& other) noexcept;
  RowSpool(const RowSpool&) = delete;
  RowSpool& operator=(const RowSpool&) = delete;

  void append(const double* row);
  long rows() const { return rows_; }
  int width() const { return width_; }
  bool on_disk() const { return descriptor_ >= 0; }

  /// Calls visit(rows, count) on consecutive blocks of rows (row r of a block at rows + r·width),
  /// all rows in order. IoError if the temporary file cannot be read back.
  void read(const std::function<void(const double* rows, long count)>& visit) const;

  /// Bytes kept in memory before the rest goes to the temporary file.
  static constexpr std::size_t kMemoryBytes = std::size_t{16} << 20;

 private:
  void spill();  // writes the buffer to the file (opening it on first use)
  int width_;
  std::string name_;
  struct Memory;                  // the in-memory part: kMemoryBytes, in huge pages where the system allows
  std::unique_ptr<Memory> memory_;  // rows not yet written to the file: the first used_ numbers
  std::size_t used_ = 0;
  std::vector<double> overflow_;  // rows beyond the memory part when no temporary file can be made
  long rows_ = 0;
  long rows_on_disk_ = 0;
  int descriptor_ = -1;
  bool memory_only_ = false;  // no temporary file could be made: everything stays in memory
};

}  // namespace delta
