#pragma once
// Output files that stay whole under failures and concurrency (docs/reliability.md, "Outputs that stay whole"):
// - a folder lock (flock) that a second process meets at once, with the holder named;
// - a run's files written into a fresh staging folder beside its output folder and swapped in
//   with one rename, so the folder holds the old complete set or the new one, never a mix;
// - single files written through a unique temporary name and a rename.
// Temporary names are unique and created exclusively (O_CREAT|O_EXCL), so a planted symlink
// never redirects a write. Failures to write are IoError naming the file and the reason.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace delta {

enum class LockWait {
  fail,  // another holder: InputError at once, naming the folder and the holder
  wait,  // another holder: block until it is done
};

/// An advisory lock (flock(2)) on a folder, held until destruction. Creates the folder (and its
/// parents) if needed. `folder()` is absolute with symlinks resolved. Refuses (InputError) a path
/// that exists and is not a folder, and, for a folder that will be `replaced` whole (a run's),
/// the working folder or one of its parents. IoError when the folder cannot be created or opened.
class FolderLock {
 public:
  /// `refuse_link`: a `folder` that is itself a symbolic link is refused (InputError), never
  /// followed (a run folder inside a sweep's output folder).
  FolderLock(const std::filesystem::path& folder, LockWait wait, bool replaced = false, bool refuse_link = false);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

  const std::filesystem::path& folder() const { return folder_; }

 private:
  friend class StagedFolder;
  std::filesystem::path folder_;
  int descriptor_ = -1;   // the folder, flock'ed
  bool created_ = false;  // this lock made the folder: removed again if left empty (and no stale
                          // staging folder can exist for it)
  bool wrote_holder_ = false;
};

/// The outputs of one run: written into staging() (a new folder beside the target, created
/// exclusively), then commit() swaps it in with renameat2(RENAME_EXCHANGE). Files of the target
/// folder other than `owned` are carried over (hard links; subfolders are moved), so an identify
/// report or a plot kept beside a log survives the next run; the `owned` names always come from
/// the new set (absent from it: absent after the swap). Without commit(), destruction removes the
/// staging folder and leaves the target as it was. A staging folder left by a killed process is
/// removed by the next StagedFolder on the same target.
class StagedFolder {
 public:
  StagedFolder(const std::filesystem::path& folder, LockWait wait, std::vector<std::string> owned, bool refuse_link = false);
  ~StagedFolder();
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;

  const std::filesystem::path& folder() const { return lock_.folder(); }
  const std::filesystem::path& staging() const { return staging_; }
  /// Swaps the staged files in. Throws IoError if it cannot; the target is then unchanged.
  void commit();

 private:
  void remove_stale_staging();
  void carry_over_files() const;
  FolderLock lock_;
  std::vector<std::string> owned_;
  std::filesystem::path staging_;
  int staging_descriptor_ = -1;  // flock'ed from birth: the folder it becomes is locked at once
  bool committed_ = false;
};

/// What write_file_atomically does with a `file` that is a symbolic link.
enum class Links {
  follow,   // write the file it points to (a user's own link to where the report should go)
  replace,  // replace the link itself with the file (inside an output folder delta-sim owns)
};

/// Writes `content` to `file` so that readers see the old file or the complete new one (a unique
/// temporary file in the same folder, then a rename). A `file` that is a symlink is resolved first
/// (Links::follow) or replaced by the file (Links::replace);
/// one that is a character device or a FIFO (/dev/null, /dev/stdout) is written directly, never
/// renamed over; a folder is refused (InputError). IoError with the reason when writing fails.
void write_file_atomically(const std::filesystem::path& file, const std::string& content, Links links = Links::follow);

/// A file too large to hold in memory (a million-point results.csv), written in pieces to a
/// unique temporary file beside `file` and renamed into place by commit(), as write_file_atomically
/// does (the same links rule; a device or a FIFO is written directly). Destroyed without commit()
/// (an exception on the way), it removes the temporary: readers only ever see a whole file.
class AtomicFile {
 public:
  AtomicFile(const std::filesystem::path& file, Links links = Links::follow);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  /// Appends text (buffered); IoError naming the file when it cannot be written.
  void write(std::string_view text);
  /// Writes what is buffered, closes and renames the file into place; IoError on failure.
  void commit();

 private:
  void flush();
  std::string shown_as_;           // the file as asked for, in messages
  std::filesystem::path target_;   // the file renamed onto (a followed link's target)
  std::filesystem::path temporary_;  // empty: writing to a device or FIFO directly
  int descriptor_ = -1;
  std::string buffer_;
};

/// write_file_atomically while holding the lock of the file's folder (waiting for it), so that a
/// run swapping that folder in at the same moment cannot drop the file (identify's report beside
/// a log). Devices and FIFOs are written as they are, without a lock.
void write_file_in_locked_folder(const std::filesystem::path& file, const std::string& content);

/// A file's name (no folder) and its bytes.
struct NamedContent {
  std::string name;
  std::string content;
};

/// Writes every file into `folder` (created if needed) under the folder's lock (waiting), as one
/// set: each is written to a unique temporary file first, and only when all are written are they
/// renamed into place. A failure on the way (a full disk) removes the temporaries and leaves the
/// folder as it was; IoError names the file. A name that is a folder or a symlink there is refused
/// (InputError). Returns the paths written, in order.
std::vector<std::filesystem::path> write_files_together(const std::filesystem::path& folder,
                                                        const std::vector<NamedContent>& files);

/// InputError "OUTPUT: is also an input (what): ..." when `output` exists and is the same file
/// (device and inode) as one of `inputs` (name, what it is): writing would destroy the input.
void refuse_output_that_is_an_input(const std::filesystem::path& output,
                                    const std::vector<std::pair<std::filesystem::path, std::string>>& inputs);

/// Creates `file` for writing, exclusively and without following a symlink; returns the
/// descriptor. IoError naming `shown_as` on failure.
int create_file_exclusively(const std::filesystem::path& file, const std::string& shown_as);

/// Writes all of `size` bytes to `descriptor`; IoError "`shown_as`: cannot write: <reason>".
void write_all(int descriptor, const char* data, std::size_t size, const std::string& shown_as);

/// The CRC-32 of a file's bytes (zlib's, as Python's zlib.crc32), and its size. IoError if unreadable.
struct FileDigest {
  std::uint64_t bytes = 0;
  std::uint32_t crc32 = 0;
};
FileDigest digest_file(const std::filesystem::path& file);
/// CRC-32 as 8 lowercase hex digits.
std::string crc32_text(std::uint32_t crc);

/// A size for people: "512 bytes", "3.4 MB", "410 GB" (powers of 1000).
std::string format_bytes(double bytes);

/// "<what>: <strerror(errnum)>".
std::string system_reason(const std::string& what, int errnum);

}  // namespace delta
