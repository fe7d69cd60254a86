#include "delta/io/output_files.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <system_error>
#include <tuple>
#include <utility>

#include "delta/io/crc32.hpp"
#include "delta/errors.hpp"

namespace delta {

namespace fs = std::filesystem;

namespace {

constexpr const char* kHolderFile = ".delta-sim.lock";  // who holds a folder's lock, for messages

// The process's umask, read without changing it (umask(2) would race with other threads).
mode_t process_umask() {
  static const mode_t mask = [] {
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("Umask:", 0) == 0) return static_cast<mode_t>(std::stoul(line.substr(6), nullptr, 8));
    }
    return static_cast<mode_t>(022);
  }();
  return mask;
}

// "pid 1234 on host, since 2026-12-14T02:30:00Z: delta-sim run data/paper.json"
std::string holder_description() {
  std::string command;
  std::ifstream cmdline("/proc/self/cmdline", std::ios::binary);
  for (std::string argument; std::getline(cmdline, argument, '\0');) {
    if (!command.empty()) command += ' ';
    command += argument;
  }
  if (command.size() > 200) command = command.substr(0, 200) + "...";
  char host[256] = "?";
  gethostname(host, sizeof host - 1);
  const std::time_t now = std::time(nullptr);
  char when[32];
  std::tm utc{};
  gmtime_r(&now, &utc);  // not std::gmtime: its one static result is shared by a sweep's workers (a race ThreadSanitizer found)
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return "pid " + std::to_string(getpid()) + " on " + host + ", since " + when + ": " + command;
}

std::string read_holder(const fs::path& folder) {
  std::ifstream in(folder / kHolderFile);
  std::string line;
  std::getline(in, line);
  return line.empty() ? "another delta-sim process" : line;
}

bool same_file(int descriptor, const fs::path& path) {
  struct stat open_stat {};
  struct stat path_stat {};
  if (fstat(descriptor, &open_stat) != 0 || stat(path.c_str(), &path_stat) != 0) return false;
  return open_stat.st_dev == path_stat.st_dev && open_stat.st_ino == path_stat.st_ino;
}

void require_not_working_folder(const fs::path& folder) {
  std::error_code error;
  const fs::path working = fs::canonical(fs::current_path(), error);
  if (error) return;
  const std::string w = working.string() + "/";
  const std::string f = folder.string() + "/";
  if (f == "//" || w.rfind(f, 0) == 0) {
    throw InputError(folder.string() +
                     ": is the working folder or one of its parents; a run's output folder is replaced "
                     "whole when the run ends, so give it a folder of its own (e.g. --out out/run1)");
  }
}

}  // namespace

std::string system_reason(const std::string& what, int errnum) {
  return what + ": " + std::strerror(errnum);
}

// ---- FolderLock -------------------------------------------------------------------------------

FolderLock::FolderLock(const fs::path& requested, LockWait wait, bool replaced, bool refuse_link) {
  std::error_code error;
  fs::path absolute = fs::absolute(requested).lexically_normal();
  if (!absolute.has_filename() && absolute != absolute.root_path()) absolute = absolute.parent_path();
  if (refuse_link) {
    if (fs::is_symlink(fs::symlink_status(absolute, error))) {
      throw InputError(requested.string() + ": is a symbolic link; delta-sim does not follow links inside its output "
                       "folders (remove it, and the run is written there as a folder of its own)");
    }
    // The parent resolved, the last name as it is: a link planted later is refused by open().
    folder_ = fs::weakly_canonical(absolute.parent_path(), error) / absolute.filename();
  } else {
    folder_ = fs::weakly_canonical(absolute, error);
  }
  if (error) folder_ = absolute;
  if (folder_.has_filename() == false && folder_ != folder_.root_path()) folder_ = folder_.parent_path();
  if (replaced) require_not_working_folder(folder_);
  while (true) {
    const fs::file_status status = fs::status(folder_, error);
    if (fs::exists(status) && !fs::is_directory(status)) {
      throw InputError(folder_.string() +
                       ": exists and is not a folder (the outputs are a folder of files: give a folder name)");
    }
    if (!fs::exists(status)) {
      std::error_code create_error;
      if (fs::create_directories(folder_, create_error)) created_ = true;
      if (create_error && !fs::is_directory(folder_)) {
        throw IoError(folder_.string() + ": cannot create the output folder: " + create_error.message());
      }
    }
    descriptor_ = open(folder_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC | (refuse_link ? O_NOFOLLOW : 0));
    if (descriptor_ < 0) {
      if (errno == ENOENT) continue;  // removed meanwhile: make it again
      if (errno == ELOOP && refuse_link) {
        throw InputError(requested.string() + ": is a symbolic link; delta-sim does not follow links inside its output folders");
      }
      throw IoError(system_reason(folder_.string() + ": cannot open the output folder", errno));
    }
    int locked = 0;
    do {
      locked = flock(descriptor_, LOCK_EX | (wait == LockWait::wait ? 0 : LOCK_NB));
    } while (locked != 0 && errno == EINTR && wait == LockWait::wait);
    if (locked != 0) {
      const int reason = errno;
      close(descriptor_);
      descriptor_ = -1;
      if (reason == EWOULDBLOCK) {
        throw InputError(folder_.string() + ": in use by " + read_holder(folder_) +
                         " (wait for it to finish, or pass --wait)");
      }
      throw IoError(system_reason(folder_.string() + ": cannot lock the output folder", reason));
    }
    // The previous holder may have swapped a new folder in while we waited: lock that one.
    if (same_file(descriptor_, folder_)) break;
    close(descriptor_);
    descriptor_ = -1;
  }
  try {
    write_file_atomically(folder_ / kHolderFile, holder_description() + "\n");
    wrote_holder_ = true;
  } catch (const IoError& error) {
    close(descriptor_);
    // The holder's note is the first file written there: its failure is the folder's.
    const std::string reason = error.what();
    const std::size_t colon = reason.rfind(": ");
    throw IoError(folder_.string() + ": cannot write in this folder" + (colon == std::string::npos ? "" : reason.substr(colon)));
  } catch (...) {
    close(descriptor_);
    throw;
  }
}

FolderLock::~FolderLock() {
  if (wrote_holder_) unlink((folder_ / kHolderFile).c_str());
  if (created_) rmdir(folder_.c_str());  // only if still empty: nothing was committed
  if (descriptor_ >= 0) close(descriptor_);  // releases the lock
}

// ---- StagedFolder -----------------------------------------------------------------------------

StagedFolder::StagedFolder(const fs::path& folder, LockWait wait, std::vector<std::string> owned, bool refuse_link)
    : lock_(folder, wait, true, refuse_link), owned_(std::move(owned)) {
  if (!lock_.created_) remove_stale_staging();
  std::string pattern = (lock_.folder().parent_path() / ("." + lock_.folder().filename().string() + ".staging-XXXXXX")).string();
  if (mkdtemp(pattern.data()) == nullptr) {
    throw IoError(system_reason(lock_.folder().string() + ": cannot create a staging folder beside it", errno));
  }
  staging_ = pattern;
  staging_descriptor_ = open(staging_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (staging_descriptor_ < 0 || flock(staging_descriptor_, LOCK_EX | LOCK_NB) != 0) {
    const int reason = errno;
    std::error_code ignored;
    fs::remove_all(staging_, ignored);
    throw IoError(system_reason(staging_.string() + ": cannot lock the staging folder", reason));
  }
}

StagedFolder::~StagedFolder() {
  if (!committed_) {
    std::error_code ignored;
    fs::remove_all(staging_, ignored);
  }
  if (staging_descriptor_ >= 0) close(staging_descriptor_);
}

// Staging folders beside the target were left by a killed process (only the lock's holder makes
// them, and we hold it). One killed right after its swap holds the old files: subfolders that the
// target lacks are moved back first, so nothing carried over is lost.
void StagedFolder::remove_stale_staging() {
  const fs::path& folder = lock_.folder();
  const std::string prefix = "." + folder.filename().string() + ".staging-";
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder.parent_path(), error)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0 || !entry.is_directory(error) || entry.is_symlink(error)) continue;
    for (const fs::directory_entry& inner : fs::directory_iterator(entry.path(), error)) {
      if (inner.is_directory(error) && !inner.is_symlink(error) && !fs::exists(folder / inner.path().filename())) {
        fs::rename(inner.path(), folder / inner.path().filename(), error);
      }
    }
    fs::remove_all(entry.path(), error);
  }
}

void StagedFolder::carry_over_files() const {
  const fs::path& folder = lock_.folder();
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder, error)) {
    const std::string name = entry.path().filename().string();
    if (name == kHolderFile || std::find(owned_.begin(), owned_.end(), name) != owned_.end()) continue;
    const fs::path target = staging_ / name;
    if (fs::exists(fs::symlink_status(target))) continue;  // the new set has its own
    const fs::file_status status = entry.symlink_status(error);
    if (fs::is_symlink(status)) {
      fs::copy_symlink(entry.path(), target, error);
    } else if (fs::is_regular_file(status)) {
      if (link(entry.path().c_str(), target.c_str()) != 0) {
        fs::copy_file(entry.path(), target, error);
        if (error) throw IoError(entry.path().string() + ": cannot carry the file over to the new outputs: " + error.message());
      }
    }
    // Subfolders (and anything else) are moved after the swap.
  }
}

void StagedFolder::commit() {
  const fs::path& folder = lock_.folder();
  if (committed_) return;
  write_file_atomically(staging_ / kHolderFile, holder_description() + "\n");
  if (chmod(staging_.c_str(), 0777 & ~process_umask()) != 0) {
    throw IoError(system_reason(staging_.string() + ": cannot set the staging folder's permissions", errno));
  }
  carry_over_files();
  if (renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, folder.c_str(), RENAME_EXCHANGE) != 0) {
    if (errno != EINVAL && errno != ENOSYS) {
      throw IoError(system_reason(folder.string() + ": cannot swap the new outputs in", errno));
    }
    // A file system without RENAME_EXCHANGE: move the old folder aside, then the new one in.
    const fs::path aside = staging_.string() + "-old";
    if (rename(folder.c_str(), aside.c_str()) != 0 || rename(staging_.c_str(), folder.c_str()) != 0) {
      const int reason = errno;
      rename(aside.c_str(), folder.c_str());
      throw IoError(system_reason(folder.string() + ": cannot move the new outputs in", reason));
    }
    staging_ = aside;
  }
  committed_ = true;
  // staging_ now names the old folder: move its subfolders over, then remove it.
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(staging_, error)) {
    const std::string name = entry.path().filename().string();
    if (std::find(owned_.begin(), owned_.end(), name) != owned_.end()) continue;
    if (!fs::exists(fs::symlink_status(folder / name))) fs::rename(entry.path(), folder / name, error);
  }
  fs::remove_all(staging_, error);
  unlink((folder / kHolderFile).c_str());
  lock_.wrote_holder_ = false;
  lock_.created_ = false;
}

// ---- Single files -----------------------------------------------------------------------------

int create_file_exclusively(const fs::path& file, const std::string& shown_as) {
  const int descriptor = open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (descriptor < 0) throw IoError(system_reason(shown_as + ": cannot create", errno));
  return descriptor;
}

void write_all(int descriptor, const char* data, std::size_t size, const std::string& shown_as) {
  while (size > 0) {
    const ssize_t written = write(descriptor, data, size);
    if (written < 0) {
      if (errno == EINTR) continue;
      throw IoError(system_reason(shown_as + ": cannot write", errno));
    }
    data += written;
    size -= static_cast<std::size_t>(written);
  }
}

namespace {

// A new file beside `file` (unique name, created exclusively: never through a planted link):
// its descriptor and path. IoError naming `shown_as`.
std::pair<int, fs::path> create_temporary_beside(const fs::path& file, const std::string& shown_as) {
  const fs::path folder = file.has_parent_path() ? file.parent_path() : fs::path(".");
  std::string pattern = (folder / ("." + file.filename().string() + ".tmp-XXXXXX")).string();
  const int descriptor = mkstemp(pattern.data());  // O_CREAT | O_EXCL
  if (descriptor < 0) throw IoError(system_reason(shown_as + ": cannot create a temporary file beside it", errno));
  return {descriptor, fs::path(pattern)};
}

// Gives a temporary file the permissions a new file gets and closes it; IoError naming `shown_as`.
void finish_temporary(int descriptor, const std::string& shown_as) {
  if (fchmod(descriptor, 0666 & ~process_umask()) != 0) {
    const int reason = errno;
    close(descriptor);
    throw IoError(system_reason(shown_as + ": cannot set permissions", reason));
  }
  if (close(descriptor) != 0) throw IoError(system_reason(shown_as + ": cannot write", errno));
}

// `content` in a new file beside `file`, with the permissions a new file gets; its path. IoError
// naming `shown_as`, and nothing left behind, when it cannot be written whole.
fs::path write_temporary_beside(const fs::path& file, const std::string& content, const std::string& shown_as) {
  const auto [descriptor, temporary] = create_temporary_beside(file, shown_as);
  try {
    write_all(descriptor, content.data(), content.size(), shown_as);
  } catch (...) {
    close(descriptor);
    unlink(temporary.c_str());
    throw;
  }
  try {
    finish_temporary(descriptor, shown_as);
  } catch (...) {
    unlink(temporary.c_str());
    throw;
  }
  return temporary;
}

}  // namespace

AtomicFile::AtomicFile(const fs::path& requested, Links links) : shown_as_(requested.string()), target_(requested) {
  std::error_code error;
  const bool link = fs::is_symlink(fs::symlink_status(requested, error));
  if (link && links == Links::follow) target_ = fs::weakly_canonical(requested, error);
  const fs::file_status status = link && links == Links::replace ? fs::symlink_status(target_, error) : fs::status(target_, error);
  if (fs::is_directory(status)) throw InputError(shown_as_ + ": is a folder (expected a file name)");
  if (fs::exists(status) && !fs::is_regular_file(status) && !fs::is_symlink(status)) {
    // A device or a FIFO: write to it as it is; renaming over it would replace the node.
    descriptor_ = open(target_.c_str(), O_WRONLY | O_CLOEXEC);
    if (descriptor_ < 0) throw IoError(system_reason(shown_as_ + ": cannot open for writing", errno));
    return;
  }
  std::tie(descriptor_, temporary_) = create_temporary_beside(target_, shown_as_);
}

AtomicFile::~AtomicFile() {
  if (descriptor_ >= 0) close(descriptor_);
  if (!temporary_.empty()) unlink(temporary_.c_str());
}

void AtomicFile::write(std::string_view text) {
  constexpr std::size_t kBufferBytes = 1 << 20;
  if (buffer_.size() + text.size() > kBufferBytes) flush();
  if (text.size() > kBufferBytes) {
    write_all(descriptor_, text.data(), text.size(), shown_as_);
  } else {
    buffer_.append(text);
  }
}

void AtomicFile::flush() {
  write_all(descriptor_, buffer_.data(), buffer_.size(), shown_as_);
  buffer_.clear();
}

void AtomicFile::commit() {
  flush();
  const int descriptor = std::exchange(descriptor_, -1);
  if (temporary_.empty()) {
    if (close(descriptor) != 0) throw IoError(system_reason(shown_as_ + ": cannot write", errno));
    return;
  }
  finish_temporary(descriptor, shown_as_);
  if (rename(temporary_.c_str(), target_.c_str()) != 0) {
    throw IoError(system_reason(shown_as_ + ": cannot rename into place", errno));  // the destructor removes it
  }
  temporary_.clear();
}

void write_file_atomically(const fs::path& requested, const std::string& content, Links links) {
  AtomicFile file(requested, links);
  file.write(content);
  file.commit();
}

void write_file_in_locked_folder(const fs::path& file, const std::string& content) {
  std::error_code error;
  const fs::file_status status = fs::status(file, error);
  if (fs::exists(status) && !fs::is_regular_file(status)) {
    write_file_atomically(file, content);  // a device, a FIFO (or a folder: refused there)
    return;
  }
  try {
    const FolderLock lock(file.has_parent_path() ? file.parent_path() : fs::path("."), LockWait::wait);
    write_file_atomically(file, content);
  } catch (const IoError& error) {
    if (std::string(error.what()).rfind(file.string(), 0) == 0) throw;
    throw IoError(file.string() + ": cannot write it: " + error.what());
  }
}

std::vector<fs::path> write_files_together(const fs::path& folder, const std::vector<NamedContent>& files) {
  const FolderLock lock(folder, LockWait::wait);
  struct Temporary {
    fs::path path;
    fs::path target;
  };
  std::vector<Temporary> temporaries;
  try {
    for (const NamedContent& file : files) {
      const fs::path target = lock.folder() / file.name;
      std::error_code error;
      const fs::file_status status = fs::symlink_status(target, error);
      if (fs::is_directory(status) || fs::is_symlink(status) || (fs::exists(status) && !fs::is_regular_file(status))) {
        throw InputError(target.string() + ": exists and is not a regular file; not replaced (move it away)");
      }
      temporaries.push_back({write_temporary_beside(target, file.content, target.string()), target});
    }
  } catch (...) {
    for (const Temporary& t : temporaries) unlink(t.path.c_str());
    throw;
  }
  std::vector<fs::path> written;
  for (std::size_t i = 0; i < temporaries.size(); ++i) {
    if (rename(temporaries[i].path.c_str(), temporaries[i].target.c_str()) != 0) {
      const int reason = errno;
      for (std::size_t k = i; k < temporaries.size(); ++k) unlink(temporaries[k].path.c_str());
      if (i == 0) throw IoError(system_reason(temporaries[i].target.string() + ": cannot rename into place", reason));
      throw IoError(system_reason(temporaries[i].target.string() + ": cannot rename into place", reason) + "; " +
                        std::to_string(i) + " of the " + std::to_string(temporaries.size()) + " files were replaced, the rest are as before",
                    false);
    }
    written.push_back(temporaries[i].target);
  }
  return written;
}

void refuse_output_that_is_an_input(const fs::path& output,
                                    const std::vector<std::pair<fs::path, std::string>>& inputs) {
  struct stat out {};
  if (stat(output.c_str(), &out) != 0 || !S_ISREG(out.st_mode)) return;  // nothing there to destroy
  for (const auto& [input, what] : inputs) {
    struct stat in {};
    if (stat(input.c_str(), &in) == 0 && in.st_dev == out.st_dev && in.st_ino == out.st_ino) {
      throw InputError(output.string() + ": is also an input of this command (" + what + " " + input.string() +
                       "), and writing the output would replace it; choose another output");
    }
  }
}

FileDigest digest_file(const fs::path& file) {
  const int descriptor = open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (descriptor < 0) throw IoError(system_reason(file.string() + ": cannot open", errno));
  FileDigest digest;
  std::uint32_t crc = 0;  // the CRC-32 of nothing
  std::vector<unsigned char> buffer(1 << 16);
  while (true) {
    const ssize_t got = read(descriptor, buffer.data(), buffer.size());
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) {
      const int reason = errno;
      close(descriptor);
      throw IoError(system_reason(file.string() + ": cannot read", reason));
    }
    if (got == 0) break;
    crc = crc32_update(crc, buffer.data(), static_cast<std::size_t>(got));
    digest.bytes += static_cast<std::uint64_t>(got);
  }
  close(descriptor);
  digest.crc32 = crc;
  return digest;
}

std::string crc32_text(std::uint32_t crc) {
  char text[9];
  std::snprintf(text, sizeof text, "%08x", crc);
  return text;
}

std::string format_bytes(double bytes) {
  const char* units[] = {"bytes", "kB", "MB", "GB", "TB", "PB", "EB"};
  int unit = 0;
  while (bytes >= 1000 && unit < 6) bytes /= 1000, ++unit;
  char text[32];
  std::snprintf(text, sizeof text, unit == 0 ? "%.0f %s" : "%.3g %s", bytes, units[unit]);
  return text;
}

}  // namespace delta
