// Fuzzes journal recovery (docs/file_formats.md, "Atomic results") over a folder laid out
// as an attacker would lay it: the input is the journal `t.yaml.commit` beside a result, its
// run record, staged temporaries, a symbolic link staged to a file outside the folder, a
// FIFO, a sub-folder, and files outside. Whatever the journal says:
//   - a read (ReadFile) renames nothing, and returns the text of a regular file of the
//     folder, never of one outside it;
//   - the folder's owner (RecoverDirectory, holding its lock) changes nothing outside the
//     folder, creates no link, and every file of the folder afterwards holds the text of
//     one of the folder's regular files before.
// A refusal is an oat::Error; any other outcome above is a defect (abort).

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>

#include "fuzz/fuzz_target.h"
#include "oat/common/file_io.h"

namespace {
namespace fs = std::filesystem;

const fs::path& Base() {
  static const fs::path base = [] {
    std::string dir = (fs::temp_directory_path() / "oat_journal_fuzz.XXXXXX").string();
    if (mkdtemp(dir.data()) == nullptr) std::abort();
    return fs::path(dir);
  }();
  return base;
}

void Put(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

/// What a path below a folder is: a regular file with its text, a link with its target, or
/// something else (a folder, a FIFO).
struct Entry {
  enum Kind { kFile, kLink, kOther } kind;
  std::string text;
  bool operator==(const Entry&) const = default;
};

std::map<std::string, Entry> Snapshot(const fs::path& root) {
  std::map<std::string, Entry> entries;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    Entry e{Entry::kOther, ""};
    if (entry.is_symlink()) {
      e = {Entry::kLink, fs::read_symlink(entry.path()).string()};
    } else if (entry.is_regular_file()) {
      std::ifstream in(entry.path());
      e = {Entry::kFile, std::string(std::istreambuf_iterator<char>(in), {})};
    }
    entries[entry.path().string()] = e;
  }
  return entries;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fs::path folder = Base() / "folder", outside = Base() / "outside";
  fs::remove_all(folder);
  fs::remove_all(outside);
  fs::create_directories(folder / "sub");
  fs::create_directories(outside);
  Put(outside / "secret", "secret");
  Put(outside / "f.tmp.ABCDEF", "outside staged");
  Put(folder / "t.yaml", "result");
  Put(folder / "t.yaml.run.yaml", "record");
  Put(folder / "t.yaml.tmp.ABCDEF", "staged result");
  Put(folder / "t.yaml.run.yaml.tmp.QWERTY", "staged record");
  Put(folder / "other", "other");
  Put(folder / "other.tmp.ABCDEF", "staged other");
  Put(folder / "sub" / "t.yaml.tmp.ABCDEF", "nested");
  fs::create_symlink(outside / "secret", folder / "t.yaml.tmp.LINK00");
  ::mkfifo((folder / "t.yaml.tmp.FIFO00").c_str(), 0644);
  Put(folder / "t.yaml.commit", oat::fuzz::Text(data, size));

  const std::string journal = (folder / "t.yaml.commit").string();
  const std::string link = (folder / "t.yaml.tmp.LINK00").string();
  std::set<std::string> texts;  // of the folder's regular files, the journal aside
  for (const auto& [path, entry] : Snapshot(folder)) {
    if (entry.kind == Entry::kFile && path != journal) texts.insert(entry.text);
  }
  const auto before = Snapshot(Base());
  for (const char* name : {"t.yaml", "t.yaml.run.yaml"}) {
    oat::fuzz::Refusable([&] {
      const std::string text = oat::ReadFile((folder / name).string());
      if (texts.count(text) == 0) std::abort();  // read through to something else
    });
    if (Snapshot(Base()) != before) std::abort();  // a read renamed something
  }
  const auto outside_before = Snapshot(outside);
  oat::fuzz::Refusable([&] {
    const oat::DirectoryLock lock(folder.string());
    oat::RecoverDirectory(lock, folder.string(), {{"t.yaml", "t.yaml.run.yaml"}}, {"sub"});
  });
  if (Snapshot(outside) != outside_before) std::abort();
  for (const auto& [path, entry] : Snapshot(folder)) {
    if (entry.kind == Entry::kLink && path != link) std::abort();  // a link moved or made
    if (entry.kind == Entry::kFile && path != journal && texts.count(entry.text) == 0) {
      std::abort();  // a file of text from elsewhere
    }
  }
  return 0;
}
