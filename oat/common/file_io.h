#pragma once

/// Whole-file reading and atomic writing (docs/file_formats.md, "Atomic results").
///
/// - One file: written to a staged temporary beside it (`<file>.tmp.XXXXXX`), fsynced and
///   renamed over the target, so a reader (or a crash) never sees a half-written file and an
///   existing file is only replaced by a complete one (WriteFileAtomically).
/// - A result and its run record, or any set of files of one folder that belong together:
///   every file is staged, then a journal naming them is written, then they are renamed into
///   place and the journal removed (WriteFilesAtomically). A kill before the journal leaves
///   the old set; after it, a reader reads the new set through the journal (ReadFile), and the
///   next writer of the set, or the owner of the folder (RecoverDirectory), completes it.
///   A journal names plain file names of its own folder only, each a regular file staged by
///   OAT's naming: anything else is refused, naming the journal, and nothing is renamed.
///   Reads never rename.
/// - A folder (a dataset): built in a temporary sibling and exchanged with the old folder in
///   one rename (StagedDirectory).
/// - An exclusive lock on a directory that a killed process cannot leave behind
///   (DirectoryLock: flock(2), released by the kernel when the holder exits), which also
///   excludes the other threads of the process.

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace oat {

/// Returns the contents of `path`; throws Error naming the path if it cannot be read, is not
/// a regular file (a FIFO is refused, not waited on), or is larger than `max_bytes` (checked
/// before reading: a configuration or trajectory file of gigabytes is refused, not parsed).
/// A pure read: if an interrupted WriteFilesAtomically of the set `path` belongs to left a
/// journal, the file is read as the journal's new set has it, and nothing is renamed; a
/// journal that is not OAT's is refused, naming it.
std::string ReadFile(const std::string& path, std::uintmax_t max_bytes = UINTMAX_MAX);

/// Throws Error naming `role` unless `path` is a usable path: not empty, no NUL byte (C's
/// file functions would cut it there, and write elsewhere).
void CheckPathText(std::string_view path, std::string_view role);

/// `path` for a message: control bytes (a NUL among them) shown escaped (\x00).
std::string QuotePath(std::string_view path);

/// `path` resolved once, for a command's outputs: symbolic links of its existing part and
/// `.` / `..` resolved (std::filesystem::weakly_canonical), so that what is printed is what
/// is written; relative to the working directory when it lies inside it, absolute otherwise.
/// Throws Error naming `role` for an empty path or a NUL byte (CheckPathText).
std::string ResolvePath(const std::string& path, std::string_view role);

/// Whether `path` lies inside `folder` or is it (`strictly` = false), or only inside it, both
/// resolved as ResolvePath does (symbolic links of their existing parts, `.` and `..`).
bool IsWithin(const std::string& path, const std::string& folder, bool strictly);

/// A path a command reads or writes, with the option or argument that named it.
struct CommandPath {
  std::string role;     ///< for messages: "-o", "--init", "trajectory", "dataset"
  std::string path;     ///< as given
  bool folder = false;  ///< a folder: every file inside it belongs to it
};

/// Throws Error naming both unless every output is distinct from every input and from the
/// other outputs: not the same file (same device and inode, when both exist), not the same
/// path after resolution (symbolic links, `..`), and neither inside the other where that one
/// is a folder (an output inside an input dataset, or an input inside an output folder).
/// Commands call it before any work, so that `-o` naming an input is refused, not obeyed.
void CheckOutputsAreNotInputs(const std::vector<CommandPath>& inputs,
                              const std::vector<CommandPath>& outputs);

/// The staged temporaries of OAT's writes: `<target>.tmp.` and six characters of mkstemp(3)'s
/// alphabet ([A-Za-z0-9]), beside the target.
inline constexpr std::string_view kStagedInfix = ".tmp.";
/// Whether the file name `name` (no folder) is a staged temporary: of `target_name` if given,
/// else of any file.
bool IsStagedTemporary(std::string_view name, std::string_view target_name = {});

/// Atomically replaces `path` with `contents` (temporary file + fsync + rename). Creates
/// missing parent directories. Throws Error naming the path on failure, leaving any
/// previous file at `path` untouched.
void WriteFileAtomically(const std::string& path, const std::string& contents);

/// (path, contents) of one file of a set.
using FileContents = std::pair<std::string, std::string>;

/// Replaces every file of `files`, all in one folder, as one unit: after a failure or a kill
/// at any point, a reader sees either all the old files or all the new ones. The journal is
/// `<files[0].first>.commit` (the set's primary file, for example a trajectory, whose run
/// record is `<primary>.run.yaml`); ReadFile of the primary or of its run record reads an
/// interrupted set as its journal has it. Writers of one folder are serialised by an
/// exclusive lock on it (flock, held for the write alone; a DirectoryLock of this thread on
/// the folder covers it), and the writer first completes an interrupted set of the same
/// primary. Throws Error naming the file whose write failed; nothing is replaced then.
void WriteFilesAtomically(const std::vector<FileContents>& files);

/// The journal of the set whose primary file is `primary`: `<primary>.commit`.
std::string JournalPath(const std::string& primary);

/// A folder written as one unit: files are written into a temporary sibling
/// (`<directory>.tmp.XXXXXX`), and Commit() puts the whole folder in place by one atomic
/// exchange with the old one (renameat2 RENAME_EXCHANGE), then removes the old one. A kill or
/// a failed write before Commit() leaves the old folder as it was.
class StagedDirectory {
 public:
  /// Refuses (Error naming the entry) to replace an existing `directory` that holds anything
  /// whose name is not in `own_names` (a folder of the user's, or a file of theirs in it),
  /// or that is not a directory.
  StagedDirectory(std::string directory, std::vector<std::string> own_names);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  /// The constructor's check alone: throws the same Error unless `directory` is absent or a
  /// folder holding only `own_names` (to refuse before the work that makes the files).
  static void CheckReplaceable(const std::string& directory,
                               const std::vector<std::string>& own_names);

  /// Writes `name` (one of `own_names`) into the staging folder.
  void Write(const std::string& name, const std::string& contents);
  /// Moves the staged folder into place; throws Error (leaving the old folder) on failure.
  void Commit();

 private:
  std::string directory_, staging_;
  std::vector<std::string> own_names_;
  bool committed_ = false;
};

/// An exclusive advisory lock (flock) on `directory`, which is created if missing. Throws
/// Error naming the directory if another process holds it, or another thread of this
/// process (a registry beside the flock: flock alone cannot tell two threads apart); within
/// one thread, locks of one directory share it (a command may hold it around a library call
/// that takes it too). Released when the last sharer is destroyed, and by the kernel when
/// the process ends however it ends; a forked child shares it until it exits. On NFS, flock
/// excludes processes of one client only: shards on other machines write to directories of
/// their own (docs/experiment.md).
class DirectoryLock {
 public:
  explicit DirectoryLock(const std::string& directory);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

  /// Whether this lock holds `directory` (the same device and inode).
  bool Holds(const std::string& directory) const;

 private:
  std::pair<unsigned long, unsigned long> key_{};  // (device, inode) of the directory
};

/// The writer's side of a folder it owns: completes the interrupted WriteFilesAtomically of
/// each of `sets` (the file names of one set, its primary first; its journal may rename onto
/// those names only), then removes the staged temporaries (IsStagedTemporary) that killed
/// writes left of those files in `directory` and of any file in its subfolders `subfolders`
/// (recursively; a staged file another journal names is kept). Throws Error unless `lock`
/// holds `directory`, and, before renaming anything, naming a journal that is not OAT's or
/// lies in a subfolder (OAT writes none there).
void RecoverDirectory(const DirectoryLock& lock, const std::string& directory,
                      const std::vector<std::vector<std::string>>& sets,
                      const std::vector<std::string>& subfolders);

/// For tests of the failure paths: the write after the next `writes` file writes (of any
/// function above) fails with Error("... injected write failure"); a negative value turns it
/// off. The environment variable OAT_TEST_FAIL_WRITE=N sets it for a whole process (the CLI
/// tests use it).
void FailWriteAfterForTesting(int writes);

}  // namespace oat
