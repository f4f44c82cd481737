#include "oat/common/file_io.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <utility>

#include "oat/common/error.h"

namespace oat {
namespace fs = std::filesystem;
namespace {

constexpr const char* kJournalSuffix = ".commit";
constexpr const char* kRecordSuffix = ".run.yaml";
/// The journal's first and last lines: a file without both is not a journal OAT wrote (OAT
/// writes it whole, by WriteFileAtomically).
constexpr std::string_view kJournalHeader =
    "# OAT commit journal 2: rename each staged file into place";
constexpr std::string_view kJournalEnd = "# end of journal";
/// A journal lists the few files of one result set (a report writes five): 64 entries of at
/// most 255-byte names are under 33 kB.
constexpr std::uintmax_t kMaxJournalBytes = 64 * 1024;
constexpr std::size_t kMaxJournalEntries = 64;
/// How long a writer waits for another writer of the same folder (which holds the folder for
/// the milliseconds of its renames) before it gives up naming the folder.
constexpr auto kWriterLockWait = std::chrono::seconds(10);

/// The injected write failure (FailWriteAfterForTesting): writes left before it, or -1.
std::atomic<int>& WritesBeforeFailure() {
  static std::atomic<int> left = [] {
    const char* value = std::getenv("OAT_TEST_FAIL_WRITE");
    return value != nullptr && value[0] != '\0' ? std::atoi(value) : -1;
  }();
  return left;
}

void MaybeInjectFailure(const std::string& path) {
  std::atomic<int>& left = WritesBeforeFailure();
  if (left.load() < 0) return;
  if (left.fetch_sub(1) == 0) throw Error("file '" + path + "': injected write failure (test)");
}

std::string ErrnoText() { return std::strerror(errno); }

/// A file descriptor closed on scope exit.
class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(Fd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  Fd& operator=(Fd&& other) noexcept {
    if (this != &other) {
      if (fd_ >= 0) ::close(fd_);
      fd_ = std::exchange(other.fd_, -1);
    }
    return *this;
  }
  int get() const { return fd_; }
  explicit operator bool() const { return fd_ >= 0; }

 private:
  int fd_;
};

void CreateParent(const fs::path& target) {
  if (!target.has_parent_path()) return;
  std::error_code ec;
  fs::create_directories(target.parent_path(), ec);
  if (ec) {
    throw Error("file '" + target.string() + "': cannot create directory '" +
                target.parent_path().string() + "': " + ec.message());
  }
}

/// What a file that is not a regular one is, for a message.
std::string KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "is a folder";
  if (S_ISFIFO(mode)) return "is a FIFO";
  if (S_ISSOCK(mode)) return "is a socket";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "is a device";
  return "is of another kind";
}

/// Whether the absolute, normalised `path` lies inside `folder` (or is it, unless `strictly`).
bool LexicallyWithin(const fs::path& path, const fs::path& folder, bool strictly) {
  const fs::path relative = path.lexically_relative(folder);
  return !relative.empty() && *relative.begin() != ".." && !(strictly && relative == ".");
}

/// Throws Error unless `path` may be written as a regular file by rename: not below /dev or
/// /proc (`-o /dev/stdout` would replace the file stdout goes to, or a device node), and not
/// a FIFO, device or socket already (a rename would replace it; /dev/null is one).
void CheckWritable(const std::string& path, const std::string& noun) {
  CheckPathText(path, noun);
  const fs::path absolute = fs::absolute(path).lexically_normal();
  if (LexicallyWithin(absolute, "/dev", false) || LexicallyWithin(absolute, "/proc", false)) {
    throw Error(noun + " '" + QuotePath(path) +
                "': below /dev or /proc; OAT writes regular files (give a file name; to see a "
                "result on the terminal, write it to a file and print that)");
  }
  struct stat info {};
  if (::lstat(path.c_str(), &info) == 0 && !S_ISREG(info.st_mode) && !S_ISLNK(info.st_mode) &&
      !S_ISDIR(info.st_mode)) {
    throw Error(noun + " '" + QuotePath(path) + "': " + KindOf(info.st_mode) +
                ", not a regular file; not replaced (give a file name)");
  }
}

/// Writes `contents` to a new temporary beside `path` (mode 0644, fsynced) and returns its
/// name; throws Error naming `path`, leaving no temporary, on failure.
std::string WriteTemporary(const std::string& path, const std::string& contents) {
  CheckWritable(path, "file");
  CreateParent(fs::path(path));
  MaybeInjectFailure(path);
  std::string tmp = path + std::string(kStagedInfix) + "XXXXXX";
  const int fd = mkstemp(tmp.data());
  if (fd < 0) throw Error("file '" + path + "': cannot create temporary file: " + ErrnoText());
  const auto fail = [&](const std::string& what) {
    const std::string reason = ErrnoText();
    ::close(fd);
    ::unlink(tmp.c_str());
    throw Error("file '" + path + "': " + what + ": " + reason);
  };
  const char* data = contents.data();
  size_t remaining = contents.size();
  while (remaining > 0) {
    const ssize_t n = ::write(fd, data, remaining);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write failed");
    }
    data += n;
    remaining -= static_cast<size_t>(n);
  }
  // mkstemp creates 0600; results are ordinary files.
  if (::fchmod(fd, 0644) != 0) fail("chmod failed");
  if (::fsync(fd) != 0) fail("fsync failed");
  if (::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw Error("file '" + path + "': close failed");
  }
  return tmp;
}

void RenameInto(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = ErrnoText();
    ::unlink(tmp.c_str());
    throw Error("file '" + path + "': rename failed: " + reason);
  }
}

/// The primary file whose journal covers `path`: `path` itself, or the result a run record
/// belongs to.
std::string PrimaryOf(const std::string& path) {
  const std::string suffix = kRecordSuffix;
  if (path.size() > suffix.size() && path.ends_with(suffix)) {
    return path.substr(0, path.size() - suffix.size());
  }
  return path;
}

/// The run record beside a result (run_record.h's naming).
std::string RecordPathOf(const std::string& primary) { return primary + kRecordSuffix; }

/// The folder a path's file lives in ("." for a bare name).
fs::path FolderOf(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

/// Reads the whole of the open regular file `fd` (its size `size`), refusing more than
/// `max_bytes` even if it grew since it was measured.
std::string ReadOpenFile(int fd, std::uintmax_t size, std::uintmax_t max_bytes,
                         const std::string& path) {
  std::string text;
  text.reserve(static_cast<size_t>(std::min(size, max_bytes)));
  char buffer[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error("file '" + path + "': read failed: " + ErrnoText());
    }
    if (n == 0) return text;
    if (text.size() + static_cast<size_t>(n) > max_bytes) {
      throw Error("file '" + path + "': more than the " + std::to_string(max_bytes) +
                  " bytes this kind of file may hold (docs/file_formats.md, \"Limits\")");
    }
    text.append(buffer, static_cast<size_t>(n));
  }
}

/// Opens `path` for reading without blocking (a FIFO in a file's place is refused, not waited
/// on) and checks that it is a regular file of at most `max_bytes`; `follow` = false refuses
/// a symbolic link too. Returns an invalid Fd for a missing file when `missing_ok`. Messages
/// start "<noun> '<path>': ".
Fd OpenRegular(const std::string& path, std::uintmax_t max_bytes, bool follow, bool missing_ok,
               std::uintmax_t* size, const std::string& noun = "file") {
  const std::string where = noun + " '" + QuotePath(path) + "': ";
  const int flags = O_RDONLY | O_NONBLOCK | O_CLOEXEC | (follow ? 0 : O_NOFOLLOW);
  Fd fd(::open(path.c_str(), flags));
  if (!fd) {
    if ((errno == ENOENT || errno == ENOTDIR) && missing_ok) return Fd();
    if (errno == ELOOP && !follow) throw Error(where + "is a symbolic link, not a regular file");
    if (errno == ENOENT || errno == ENOTDIR) {
      throw Error(where + "does not exist or is not a regular file");
    }
    throw Error(where + "cannot be opened for reading: " + ErrnoText());
  }
  struct stat info {};
  if (::fstat(fd.get(), &info) != 0) throw Error(where + "cannot stat it: " + ErrnoText());
  if (!S_ISREG(info.st_mode)) throw Error(where + KindOf(info.st_mode) + ", not a regular file");
  const auto bytes = static_cast<std::uintmax_t>(info.st_size);
  if (bytes > max_bytes) {
    throw Error(where + std::to_string(bytes) + " bytes, more than the " +
                std::to_string(max_bytes) +
                " this kind of file may hold (docs/file_formats.md, \"Limits\")");
  }
  // Back to blocking reads (O_NONBLOCK only kept open(2) from waiting on a FIFO).
  ::fcntl(fd.get(), F_SETFL, ::fcntl(fd.get(), F_GETFL) & ~O_NONBLOCK);
  *size = bytes;
  return fd;
}

/// One rename a journal asks for: plain names in the journal's folder.
struct JournalEntry {
  std::string staged, target;
};

/// A plain file name: no folder, not "." or "..", no control bytes.
bool IsPlainName(std::string_view name) {
  if (name.empty() || name == "." || name == ".." || name.size() > 255) return false;
  return std::none_of(name.begin(), name.end(), [](char c) {
    return c == '/' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
  });
}

/// The journal `journal_path`, checked: absent (nullopt), or a regular file (not a symbolic
/// link, FIFO or folder) of at most kMaxJournalBytes that OAT wrote, whose every entry is a
/// rename of a staged temporary of a plain file name in the journal's folder onto that file,
/// where the staged file, if still there, is a regular file and the target is not a folder.
/// Throws Error naming the journal otherwise.
std::optional<std::vector<JournalEntry>> ReadJournal(
    const std::string& journal_path, const std::vector<std::string>& allowed_targets = {}) {
  constexpr std::string_view kNothingRenamed =
      "; nothing was renamed (remove the journal if OAT did not write it; "
      "docs/file_formats.md, \"Atomic results\")";
  const auto refuse = [&](const std::string& what) -> Error {
    return Error("journal '" + QuotePath(journal_path) + "': " + what +
                 std::string(kNothingRenamed));
  };
  std::string text;
  try {
    std::uintmax_t size = 0;
    const Fd fd = OpenRegular(journal_path, kMaxJournalBytes, /*follow=*/false,
                              /*missing_ok=*/true, &size, "journal");
    if (!fd) return std::nullopt;
    text = ReadOpenFile(fd.get(), size, kMaxJournalBytes, journal_path);
  } catch (const Error& e) {
    // A symbolic link, a FIFO, a folder, too large: the message names the journal already.
    throw Error(e.what() + std::string(kNothingRenamed));
  }
  std::vector<std::string_view> lines;
  for (std::string_view rest = text; !rest.empty();) {
    const size_t newline = rest.find('\n');
    if (newline == std::string_view::npos) throw refuse("its last line is cut (no newline)");
    lines.push_back(rest.substr(0, newline));
    rest.remove_prefix(newline + 1);
  }
  if (lines.size() < 2 || lines.front() != kJournalHeader || lines.back() != kJournalEnd) {
    throw refuse("is not an OAT commit journal (its first line must be '" +
                 std::string(kJournalHeader) + "' and its last '" + std::string(kJournalEnd) +
                 "')");
  }
  std::vector<JournalEntry> entries;
  const fs::path folder = FolderOf(journal_path);
  for (size_t i = 1; i + 1 < lines.size(); ++i) {
    const std::string_view line = lines[i];
    const size_t tab = line.find('\t');
    const std::string staged(line.substr(0, tab));
    const std::string target(tab == std::string_view::npos ? "" : line.substr(tab + 1));
    const std::string where = "line " + std::to_string(i + 1) + " ('" + QuotePath(line) + "')";
    if (tab == std::string_view::npos) throw refuse(where + " is not 'staged<TAB>target'");
    if (!IsPlainName(staged) || !IsPlainName(target)) {
      throw refuse(where +
                   " names a path outside its own folder: a journal may only name files "
                   "beside it, by plain name");
    }
    if (!IsStagedTemporary(staged, target)) {
      throw refuse(where + ": '" + staged + "' is not a staged temporary of '" + target + "'");
    }
    for (const JournalEntry& other : entries) {
      if (other.target == target) throw refuse(where + " renames onto '" + target + "' twice");
    }
    // A journal belongs to its primary file: it names it first, and a writer completes only
    // a journal of the set it writes itself.
    const std::string primary = fs::path(journal_path).filename().string();
    if (entries.empty() && target + kJournalSuffix != primary) {
      throw refuse(where + " does not name the journal's own file first ('" +
                   primary.substr(0, primary.size() - std::string(kJournalSuffix).size()) + "')");
    }
    if (entries.size() == kMaxJournalEntries) {
      throw refuse("lists more than " + std::to_string(kMaxJournalEntries) + " files");
    }
    struct stat info {};
    if (::lstat((folder / staged).c_str(), &info) == 0) {
      if (!S_ISREG(info.st_mode)) {
        throw refuse(
            where + ": the staged '" + staged + "' " +
            (S_ISLNK(info.st_mode) ? std::string("is a symbolic link") : KindOf(info.st_mode)) +
            ", not a regular file");
      }
      if (info.st_nlink > 1) {
        throw refuse(where + ": the staged '" + staged +
                     "' has other hard links (OAT's staged files have none)");
      }
    } else if (errno != ENOENT) {
      throw refuse(where + ": cannot stat '" + staged + "': " + ErrnoText());
    }
    if (::lstat((folder / target).c_str(), &info) == 0 && S_ISDIR(info.st_mode)) {
      throw refuse(where + ": the target '" + target + "' is a folder");
    }
    if (!allowed_targets.empty() && std::find(allowed_targets.begin(), allowed_targets.end(),
                                              target) == allowed_targets.end()) {
      throw refuse(where + " renames onto '" + target + "', which is not a file of its set");
    }
    entries.push_back({staged, target});
  }
  return entries;
}

/// Completes the interrupted set of `journal_path`, whose writer holds the folder: renames
/// what the checked journal lists, every target one of the file names `set` (an entry whose
/// staged file is gone was renamed already), then removes the journal.
void CompleteJournal(const std::string& journal_path, const std::vector<std::string>& set) {
  const std::optional<std::vector<JournalEntry>> entries = ReadJournal(journal_path, set);
  if (!entries) return;
  const fs::path folder = FolderOf(journal_path);
  const Fd dir(::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (!dir) throw Error("journal '" + journal_path + "': cannot open its folder: " + ErrnoText());
  for (const JournalEntry& entry : *entries) {
    if (::renameat(dir.get(), entry.staged.c_str(), dir.get(), entry.target.c_str()) != 0 &&
        errno != ENOENT) {
      throw Error("file '" + (folder / entry.target).string() +
                  "': completing an interrupted write (" + journal_path +
                  ") failed: " + ErrnoText());
    }
  }
  ::fsync(dir.get());
  ::unlinkat(dir.get(), fs::path(journal_path).filename().c_str(), 0);
}

/// The directories this process holds (by device and inode): the lock's fd, the thread that
/// holds it and how many DirectoryLock objects of that thread share it. A second lock of a
/// directory the same thread holds already (a command that locks for its whole run, then the
/// library call inside it; the same directory named twice) shares the first one; another
/// thread's is refused, as another process's is by flock.
struct HeldLock {
  int fd = -1;
  int count = 0;
  std::thread::id owner;
};
using LockKey = std::pair<unsigned long, unsigned long>;
std::mutex held_mutex;  // constant-initialised
std::map<LockKey, HeldLock>& HeldLocks() {
  static std::map<LockKey, HeldLock> held;
  return held;
}

/// The (device, inode) of the open file `fd`.
LockKey KeyOf(int fd, const std::string& directory) {
  struct stat info {};
  if (::fstat(fd, &info) != 0) {
    throw Error("directory '" + directory + "': cannot stat it: " + ErrnoText());
  }
  return {info.st_dev, info.st_ino};
}

/// A writer's hold on the folder of a set (WriteFilesAtomically) for the milliseconds of its
/// write: an exclusive flock on the folder, waited for up to kWriterLockWait; none needed
/// where this thread holds a DirectoryLock of the folder (the owner's writes).
class FolderWriteLock {
 public:
  explicit FolderWriteLock(const fs::path& folder) {
    std::error_code ec;
    fs::create_directories(folder, ec);
    Fd fd(::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
    if (!fd) {
      throw Error("directory '" + folder.string() + "': cannot open it: " + ErrnoText());
    }
    const LockKey key = KeyOf(fd.get(), folder.string());
    {
      const std::lock_guard<std::mutex> guard(held_mutex);
      const auto it = HeldLocks().find(key);
      if (it != HeldLocks().end() && it->second.owner == std::this_thread::get_id()) return;
    }
    const auto deadline = std::chrono::steady_clock::now() + kWriterLockWait;
    while (::flock(fd.get(), LOCK_EX | LOCK_NB) != 0) {
      if (errno != EWOULDBLOCK && errno != EINTR) {
        throw Error("directory '" + folder.string() + "': cannot lock it: " + ErrnoText());
      }
      if (std::chrono::steady_clock::now() > deadline) {
        throw Error("directory '" + folder.string() +
                    "': in use by another oat process or thread (an experiment holds it, or "
                    "another write did not finish in 10 s); wait for it or write elsewhere");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    fd_ = std::move(fd);  // closing it releases the flock
  }

 private:
  Fd fd_;
};

}  // namespace

void FailWriteAfterForTesting(int writes) { WritesBeforeFailure() = writes; }

std::string QuotePath(std::string_view path) {
  std::string out;
  for (const char c : path) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte == 0x7f) {
      char escaped[8];
      std::snprintf(escaped, sizeof(escaped), "\\x%02X", byte);
      out += escaped;
    } else {
      out += c;
    }
  }
  return out;
}

void CheckPathText(std::string_view path, std::string_view role) {
  if (path.empty()) throw Error(std::string(role) + ": the path is empty; give a file name");
  if (path.find('\0') != std::string_view::npos) {
    throw Error(std::string(role) + " = '" + QuotePath(path) +
                "': the path holds a NUL byte, which no file name can hold");
  }
}

std::string ResolvePath(const std::string& path, std::string_view role) {
  CheckWritable(path, std::string(role));
  std::error_code ec;
  const fs::path resolved = fs::weakly_canonical(fs::absolute(path), ec);
  if (ec) throw Error(std::string(role) + " = '" + path + "': cannot resolve it: " + ec.message());
  CheckWritable(resolved.string(), std::string(role));
  const fs::path cwd = fs::current_path(ec);
  if (!ec) {
    const fs::path relative = resolved.lexically_relative(cwd);
    if (!relative.empty() && *relative.begin() != "..") {
      // A folder given with a trailing slash keeps it (it names a folder, not a file).
      const std::string text = relative.string();
      return path.back() == '/' && text != "." ? text + "/" : text;
    }
  }
  return resolved.string();
}

bool IsWithin(const std::string& path, const std::string& folder, bool strictly) {
  std::error_code ec;
  return LexicallyWithin(fs::weakly_canonical(fs::absolute(path), ec),
                         fs::weakly_canonical(fs::absolute(folder), ec), strictly);
}

bool IsStagedTemporary(std::string_view name, std::string_view target_name) {
  constexpr size_t kRandom = 6;
  if (name.size() <= kStagedInfix.size() + kRandom) return false;
  const std::string_view stem = name.substr(0, name.size() - kStagedInfix.size() - kRandom);
  if (name.substr(stem.size(), kStagedInfix.size()) != kStagedInfix) return false;
  if (!target_name.empty() && stem != target_name) return false;
  const std::string_view random = name.substr(name.size() - kRandom);
  return std::all_of(random.begin(), random.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
  });
}

std::string JournalPath(const std::string& primary) { return primary + kJournalSuffix; }

std::string ReadFile(const std::string& path, std::uintmax_t max_bytes) {
  CheckPathText(path, "file");
  // An interrupted set: read this file as the journal's new set has it, renaming nothing.
  std::string source = path;
  const fs::path folder = FolderOf(path);
  const std::string name = fs::path(path).filename().string();
  if (const auto entries = ReadJournal(JournalPath(PrimaryOf(path)))) {
    for (const JournalEntry& entry : *entries) {
      if (entry.target == name) source = (folder / entry.staged).string();
    }
  }
  std::uintmax_t size = 0;
  Fd fd;
  if (source != path) {
    // The staged file: a regular file, not a link; gone if the writer renamed it meanwhile.
    fd = OpenRegular(source, max_bytes, /*follow=*/false, /*missing_ok=*/true, &size);
  }
  if (!fd) {
    source = path;
    fd = OpenRegular(path, max_bytes, /*follow=*/true, /*missing_ok=*/false, &size);
  }
  return ReadOpenFile(fd.get(), size, max_bytes, path);
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  RenameInto(WriteTemporary(path, contents), path);
}

void WriteFilesAtomically(const std::vector<FileContents>& files) {
  if (files.empty()) return;
  if (files.size() == 1) return WriteFileAtomically(files[0].first, files[0].second);
  const std::string& primary = files[0].first;
  const fs::path folder = FolderOf(primary);
  for (const auto& [path, contents] : files) {
    CheckPathText(path, "file");
    // A journal names the files of its own folder only.
    if (FolderOf(path).lexically_normal() != folder.lexically_normal()) {
      throw Error("file '" + path + "': a set written as one unit lies in one folder ('" +
                  folder.string() + "')");
    }
  }
  std::vector<std::string> names;  // the set's file names, which its journal may rename onto
  for (const auto& [path, contents] : files) names.push_back(fs::path(path).filename().string());
  names.push_back(fs::path(RecordPathOf(primary)).filename().string());
  const FolderWriteLock lock(folder);
  // This writer holds the folder: an interrupted set of the same primary is completed first.
  CompleteJournal(JournalPath(primary), names);
  // Every rename after the journal must succeed: a directory in a file's place is refused
  // before anything is staged.
  for (const auto& [path, contents] : files) {
    std::error_code ec;
    if (fs::is_directory(path, ec) || path.back() == '/') {
      throw Error("file '" + path + "': is a directory; give a file name");
    }
  }
  // Stage every file, then write the journal: plain names (the journal names its own folder's
  // files only), one "staged<TAB>final" per line. On a failure remove what was staged:
  // nothing is replaced.
  std::vector<std::string> staged;
  try {
    for (const auto& [path, contents] : files) staged.push_back(WriteTemporary(path, contents));
    std::string journal = std::string(kJournalHeader) + "\n";
    for (size_t i = 0; i < files.size(); ++i) {
      journal += fs::path(staged[i]).filename().string() + "\t" +
                 fs::path(files[i].first).filename().string() + "\n";
    }
    journal += std::string(kJournalEnd) + "\n";
    WriteFileAtomically(JournalPath(primary), journal);
  } catch (const Error&) {
    for (const std::string& tmp : staged) ::unlink(tmp.c_str());
    throw;
  }
  // Committed: from here on the new set is what a reader sees.
  CompleteJournal(JournalPath(primary), names);
}

void StagedDirectory::CheckReplaceable(const std::string& directory,
                                       const std::vector<std::string>& own_names) {
  CheckPathText(directory, "folder");
  std::error_code ec;
  if (fs::exists(fs::symlink_status(directory, ec))) {
    if (fs::is_symlink(fs::symlink_status(directory, ec))) {
      throw Error("folder '" + directory +
                  "': is a symbolic link; give the folder it points to (the whole folder is "
                  "replaced, and would replace the link)");
    }
    if (!fs::is_directory(fs::symlink_status(directory, ec))) {
      throw Error("folder '" + directory + "': exists and is not a directory; not replacing it");
    }
    fs::directory_iterator entries(directory, ec);
    if (ec) throw Error("folder '" + directory + "': cannot list it: " + ec.message());
    for (const fs::directory_entry& entry : entries) {
      const std::string name = entry.path().filename().string();
      if (entry.is_directory(ec) && !entry.is_symlink(ec)) {
        // Every name this output writes is a file: a folder by one of them is the user's.
        throw Error("folder '" + directory + "': '" + name +
                    "' is a folder; not replacing the folder (write to a new folder, or "
                    "remove it)");
      }
      if (std::find(own_names.begin(), own_names.end(), name) == own_names.end()) {
        throw Error("folder '" + directory + "' holds '" + name +
                    "', which this output does not write; not replacing the folder (write to a "
                    "new folder, or remove it)");
      }
    }
  }
}

StagedDirectory::StagedDirectory(std::string directory, std::vector<std::string> own_names)
    : directory_(std::move(directory)), own_names_(std::move(own_names)) {
  CheckPathText(directory_, "folder");
  CheckReplaceable(directory_, own_names_);
  const fs::path target = fs::path(directory_).lexically_normal();
  const std::string base = (target.filename().empty() ? target.parent_path() : target).string();
  CreateParent(fs::path(base));
  std::string staging = base + ".tmp.XXXXXX";
  if (mkdtemp(staging.data()) == nullptr) {
    throw Error("folder '" + directory_ + "': cannot create a staging folder: " + ErrnoText());
  }
  ::chmod(staging.c_str(), 0755);
  staging_ = staging;
}

StagedDirectory::~StagedDirectory() {
  if (committed_ || staging_.empty()) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void StagedDirectory::Write(const std::string& name, const std::string& contents) {
  if (std::find(own_names_.begin(), own_names_.end(), name) == own_names_.end()) {
    throw Error("folder '" + directory_ + "': '" + name + "' is not one of its files");
  }
  WriteFileAtomically((fs::path(staging_) / name).string(), contents);
}

void StagedDirectory::Commit() {
  std::error_code ec;
  const std::string target = fs::path(directory_).lexically_normal().string();
  const int dir_fd = ::open(staging_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
  if (!fs::exists(fs::symlink_status(target, ec))) {
    if (std::rename(staging_.c_str(), target.c_str()) != 0) {
      throw Error("folder '" + directory_ + "': rename failed: " + ErrnoText());
    }
    committed_ = true;
    return;
  }
  // Exchange the two folders in one step; the old one is then at the staging path.
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) != 0) {
    if (errno != EINVAL && errno != ENOSYS) {
      throw Error("folder '" + directory_ + "': exchange failed: " + ErrnoText());
    }
    // A file system without RENAME_EXCHANGE: move the old folder aside first. A kill between
    // the two renames leaves the old folder complete at `<directory>.old.XXXXXX`.
    std::string aside = target + ".old.XXXXXX";
    if (mkdtemp(aside.data()) == nullptr || ::rmdir(aside.c_str()) != 0 ||
        std::rename(target.c_str(), aside.c_str()) != 0) {
      throw Error("folder '" + directory_ + "': replacing it failed: " + ErrnoText());
    }
    if (std::rename(staging_.c_str(), target.c_str()) != 0) {
      const std::string reason = ErrnoText();
      std::rename(aside.c_str(), target.c_str());  // the old folder back
      throw Error("folder '" + directory_ + "': replacing it failed: " + reason);
    }
    staging_ = aside;
  }
  committed_ = true;
  fs::remove_all(staging_, ec);
}

DirectoryLock::DirectoryLock(const std::string& directory) {
  CheckPathText(directory, "directory");
  std::error_code ec;
  fs::create_directories(directory, ec);
  if (ec) throw Error("directory '" + directory + "': cannot create it: " + ec.message());
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw Error("directory '" + directory + "': cannot open it: " + ErrnoText());
  try {
    key_ = KeyOf(fd, directory);
  } catch (const Error&) {
    ::close(fd);
    throw;
  }
  const std::lock_guard<std::mutex> guard(held_mutex);
  HeldLock& held = HeldLocks()[key_];
  if (held.count > 0) {
    ::close(fd);
    if (held.owner != std::this_thread::get_id()) {
      key_ = {};
      throw Error("directory '" + directory +
                  "': in use by another thread of this process (it holds the directory's "
                  "lock); wait for it to finish or use another directory");
    }
    ++held.count;
    return;
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const bool busy = errno == EWOULDBLOCK;
    const std::string reason = ErrnoText();
    ::close(fd);
    HeldLocks().erase(key_);
    key_ = {};
    throw Error("directory '" + directory + "': " +
                (busy ? std::string("in use by another oat process (it holds the directory's "
                                    "lock); wait for it to finish or use another directory")
                      : "cannot lock it: " + reason));
  }
  held = {fd, 1, std::this_thread::get_id()};
}

DirectoryLock::~DirectoryLock() {
  const std::lock_guard<std::mutex> guard(held_mutex);
  const auto it = HeldLocks().find(key_);
  if (it == HeldLocks().end() || --it->second.count > 0) return;
  ::close(it->second.fd);
  HeldLocks().erase(it);
}

bool DirectoryLock::Holds(const std::string& directory) const {
  struct stat info {};
  return ::stat(directory.c_str(), &info) == 0 && LockKey{info.st_dev, info.st_ino} == key_;
}

void RecoverDirectory(const DirectoryLock& lock, const std::string& directory,
                      const std::vector<std::vector<std::string>>& sets,
                      const std::vector<std::string>& subfolders) {
  if (!lock.Holds(directory)) {
    throw Error("directory '" + directory + "': recovering it needs its lock (DirectoryLock)");
  }
  const auto journal_of = [&](const std::vector<std::string>& set) {
    return JournalPath((fs::path(directory) / set.front()).string());
  };
  // OAT writes no set in the subfolders: a journal there is not OAT's (it would make a read
  // see another file than the one recovery leaves).
  std::error_code ec;
  const auto walk = [&](const auto& visit) {
    for (const std::string& sub : subfolders) {
      const fs::path root = fs::path(directory) / sub;
      if (!fs::is_directory(fs::symlink_status(root, ec))) continue;
      for (auto it = fs::recursive_directory_iterator(root, ec);
           it != fs::recursive_directory_iterator(); it.increment(ec)) {
        if (ec) break;
        if (it->is_directory(ec) && !it->is_symlink(ec) &&
            IsStagedTemporary(it->path().filename().string())) {
          it.disable_recursion_pending();  // a staging folder's contents are not walked
          continue;
        }
        visit(*it);
      }
    }
  };
  walk([&](const fs::directory_entry& entry) {
    if (entry.path().extension() == kJournalSuffix) {
      throw Error("journal '" + entry.path().string() +
                  "': OAT writes no journal there (its files are written one by one); nothing "
                  "was renamed (remove it if OAT did not write it)");
    }
  });
  // Every journal is checked before any is completed: a foreign one renames nothing.
  for (const std::vector<std::string>& set : sets) ReadJournal(journal_of(set), set);
  for (const std::vector<std::string>& set : sets) CompleteJournal(journal_of(set), set);
  // What killed writes left: regular files of the staged naming whose target is one of the
  // folder's own files (a set's, or in a subfolder any), never a link's target. A staged file
  // that another journal names is kept: that journal is not this owner's to complete.
  std::vector<std::string> named;
  for (const auto& entry : fs::directory_iterator(directory, ec)) {
    if (entry.path().extension() != kJournalSuffix) continue;
    try {
      if (const auto entries = ReadJournal(entry.path().string())) {
        for (const JournalEntry& e : *entries) named.push_back(e.staged);
      }
    } catch (const Error&) {
    }
  }
  const auto stale_of = [&](const fs::directory_entry& entry,
                            const std::vector<std::string>* targets) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file(ec) || entry.is_symlink(ec) || !IsStagedTemporary(name)) return;
    const std::string target = name.substr(0, name.size() - kStagedInfix.size() - 6);
    if (targets != nullptr && std::find(targets->begin(), targets->end(), target) == targets->end())
      return;
    if (std::find(named.begin(), named.end(), name) != named.end()) return;
    fs::remove(entry.path(), ec);
  };
  std::vector<std::string> own;
  for (const std::vector<std::string>& set : sets) own.insert(own.end(), set.begin(), set.end());
  for (const auto& entry : fs::directory_iterator(directory, ec)) stale_of(entry, &own);
  walk([&](const fs::directory_entry& entry) { stale_of(entry, nullptr); });
}

void CheckOutputsAreNotInputs(const std::vector<CommandPath>& inputs,
                              const std::vector<CommandPath>& outputs) {
  struct Resolved {
    const CommandPath* path;
    fs::path resolved;
    std::optional<LockKey> key;  // when it exists
  };
  const auto resolve = [](const CommandPath& p) {
    CheckPathText(p.path, p.role);
    std::error_code ec;
    Resolved r{&p, fs::weakly_canonical(fs::absolute(p.path), ec), std::nullopt};
    if (ec) r.resolved = fs::absolute(p.path).lexically_normal();
    struct stat info {};
    if (::stat(p.path.c_str(), &info) == 0) r.key = LockKey{info.st_dev, info.st_ino};
    return r;
  };
  const auto inside = [](const fs::path& child, const fs::path& folder) {
    return LexicallyWithin(child, folder, /*strictly=*/true);
  };
  const auto clash = [&](const Resolved& out, const Resolved& other, bool other_is_output) {
    std::string why;
    if ((out.key && other.key && *out.key == *other.key) || out.resolved == other.resolved) {
      why = "is the same file as";
    } else if (other.path->folder && inside(out.resolved, other.resolved)) {
      why = "lies inside";
    } else if (out.path->folder && inside(other.resolved, out.resolved)) {
      why = "would replace the folder holding";
    } else {
      return;
    }
    throw Error(out.path->role + " '" + out.path->path + "' " + why + " the " +
                (other_is_output ? "output " : "input ") + other.path->role + " '" +
                other.path->path + "'; " +
                (other_is_output ? "give each output its own path"
                                 : "an output never overwrites an input: write elsewhere"));
  };
  std::vector<Resolved> in, out;
  for (const CommandPath& p : inputs) {
    if (!p.path.empty()) in.push_back(resolve(p));
  }
  for (const CommandPath& p : outputs) {
    if (!p.path.empty()) out.push_back(resolve(p));
  }
  for (size_t i = 0; i < out.size(); ++i) {
    for (const Resolved& input : in) clash(out[i], input, false);
    for (size_t j = 0; j < i; ++j) clash(out[i], out[j], true);
  }
}

}  // namespace oat
