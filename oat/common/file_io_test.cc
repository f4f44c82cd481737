#include "oat/common/file_io.h"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "oat/common/error.h"
#include "oat/common/test_errors.h"

namespace oat {
namespace {

namespace fs = std::filesystem;

class FileIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("oat_file_io_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(FileIoTest, WriteThenReadRoundTripsAndCreatesDirectories) {
  const std::string path = (dir_ / "a" / "b" / "file.txt").string();
  WriteFileAtomically(path, "hello\nworld\n");
  EXPECT_EQ(ReadFile(path), "hello\nworld\n");
  WriteFileAtomically(path, "replaced");
  EXPECT_EQ(ReadFile(path), "replaced");
}

TEST_F(FileIoTest, LeavesNoTemporaryFilesBehind) {
  const std::string path = (dir_ / "file.txt").string();
  WriteFileAtomically(path, "x");
  int count = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_)) ++count;
  EXPECT_EQ(count, 1);
}

TEST_F(FileIoTest, MissingFileErrorNamesThePath) {
  const std::string path = (dir_ / "missing.yaml").string();
  try {
    ReadFile(path);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr(path));
  }
}

TEST_F(FileIoTest, FailedWriteKeepsThePreviousFile) {
  fs::create_directories(dir_);
  const std::string path = (dir_ / "keep.txt").string();
  WriteFileAtomically(path, "original");
  // A target whose "parent directory" is a regular file cannot be written.
  EXPECT_THROW(WriteFileAtomically(path + "/child.txt", "new"), Error);
  EXPECT_EQ(ReadFile(path), "original");
}

// The units of several files: FileIoTest's directory, made, and no injected failure left.
class AtomicUnitTest : public FileIoTest {
 protected:
  void SetUp() override {
    FileIoTest::SetUp();
    fs::create_directories(dir_);
  }
  void TearDown() override {
    FailWriteAfterForTesting(-1);
    FileIoTest::TearDown();
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> Entries() const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      names.push_back(entry.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    return names;
  }
};

// A failure at any file of a set leaves every old file and no temporary: the set is one unit.
TEST_F(AtomicUnitTest, AFailedWriteOfAnyFileLeavesTheOldSet) {
  const std::vector<FileContents> old_set{{Path("r.yaml"), "old result"},
                                          {Path("r.yaml.run.yaml"), "old record"}};
  WriteFilesAtomically(old_set);
  for (int fail_at = 0; fail_at < 3; ++fail_at) {  // each file, then the journal
    FailWriteAfterForTesting(fail_at);
    EXPECT_THROW(WriteFilesAtomically(
                     {{Path("r.yaml"), "new result"}, {Path("r.yaml.run.yaml"), "new record"}}),
                 Error)
        << fail_at;
    FailWriteAfterForTesting(-1);
    EXPECT_EQ(ReadFile(Path("r.yaml")), "old result") << fail_at;
    EXPECT_EQ(ReadFile(Path("r.yaml.run.yaml")), "old record") << fail_at;
    EXPECT_EQ(Entries(), (std::vector<std::string>{"r.yaml", "r.yaml.run.yaml"})) << fail_at;
  }
  WriteFilesAtomically({{Path("r.yaml"), "new result"}, {Path("r.yaml.run.yaml"), "new record"}});
  EXPECT_EQ(ReadFile(Path("r.yaml")), "new result");
  EXPECT_EQ(ReadFile(Path("r.yaml.run.yaml")), "new record");
  EXPECT_EQ(Entries(), (std::vector<std::string>{"r.yaml", "r.yaml.run.yaml"}));
}

// The journal WriteFilesAtomically writes, for tests that leave a set interrupted.
std::string Journal(const std::vector<std::pair<std::string, std::string>>& renames) {
  std::string text = "# OAT commit journal 2: rename each staged file into place\n";
  for (const auto& [staged, target] : renames) text += staged + "\t" + target + "\n";
  return text + "# end of journal\n";
}

// A kill after the journal, before the renames: a reader of either file reads the new set,
// and renames nothing (reads are pure); the owner of the folder completes it.
TEST_F(AtomicUnitTest, AnInterruptedSetIsReadNewButCompletedOnlyByAWriter) {
  WriteFilesAtomically({{Path("r.yaml"), "old"}, {Path("r.yaml.run.yaml"), "old record"}});
  WriteFileAtomically(Path("r.yaml.tmp.AAAAAA"), "new");
  WriteFileAtomically(Path("r.yaml.run.yaml.tmp.BBBBBB"), "new record");
  WriteFileAtomically(Path("r.yaml.commit"),
                      Journal({{"r.yaml.tmp.AAAAAA", "r.yaml"},
                               {"r.yaml.run.yaml.tmp.BBBBBB", "r.yaml.run.yaml"}}));
  const std::vector<std::string> interrupted = Entries();
  EXPECT_EQ(ReadFile(Path("r.yaml.run.yaml")), "new record");  // the record's reader too
  EXPECT_EQ(ReadFile(Path("r.yaml")), "new");
  EXPECT_EQ(Entries(), interrupted);  // nothing renamed by the reads
  {
    const DirectoryLock lock(dir_.string());
    RecoverDirectory(lock, dir_.string(), {{"r.yaml", "r.yaml.run.yaml"}}, {});
  }
  EXPECT_EQ(Entries(), (std::vector<std::string>{"r.yaml", "r.yaml.run.yaml"}));
  EXPECT_EQ(ReadFile(Path("r.yaml")), "new");
  EXPECT_EQ(ReadFile(Path("r.yaml.run.yaml")), "new record");
}

// The next writer of the same set completes an interrupted one before writing its own.
TEST_F(AtomicUnitTest, TheNextWriterOfASetCompletesItsInterruptedWrite) {
  WriteFileAtomically(Path("r.yaml.tmp.AAAAAA"), "interrupted");
  WriteFileAtomically(Path("r.yaml.commit"), Journal({{"r.yaml.tmp.AAAAAA", "r.yaml"}}));
  WriteFilesAtomically({{Path("r.yaml"), "new"}, {Path("r.yaml.run.yaml"), "record"}});
  EXPECT_EQ(Entries(), (std::vector<std::string>{"r.yaml", "r.yaml.run.yaml"}));
  EXPECT_EQ(ReadFile(Path("r.yaml")), "new");
}

// Two writers of one set at once (the "destroys another writer's result"): the set
// left in place is one writer's whole, and no temporary or journal is left. Without the
// folder's writer lock, one writer removed the other's journal before it was read, and that
// writer's set was never renamed.
TEST_F(AtomicUnitTest, ConcurrentWritersOfOneSetTakeTurns) {
  constexpr int kWrites = 40;
  std::vector<std::thread> writers;
  for (const char* who : {"a", "b"}) {
    writers.emplace_back([&, who] {
      for (int i = 0; i < kWrites; ++i) {
        const std::string tag = std::string(who) + std::to_string(i);
        WriteFilesAtomically({{Path("r.yaml"), tag}, {Path("r.yaml.run.yaml"), tag + " record"}});
      }
    });
  }
  for (std::thread& writer : writers) writer.join();
  EXPECT_EQ(ReadFile(Path("r.yaml.run.yaml")), ReadFile(Path("r.yaml")) + " record");
  EXPECT_EQ(Entries(), (std::vector<std::string>{"r.yaml", "r.yaml.run.yaml"}));
}

TEST_F(AtomicUnitTest, RecoveryNeedsTheFoldersLock) {
  EXPECT_THAT(oat::testing::ErrorOf([&] {
                const DirectoryLock other(Path("other"));
                RecoverDirectory(other, dir_.string(), {{"r.yaml"}}, {});
              }),
              ::testing::HasSubstr("needs its lock"));
}

// Stale temporaries of killed writes go, in the folder and the named subfolders; a user's
// file of a similar name, a link and a staging folder's contents stay.
TEST_F(AtomicUnitTest, RecoveryRemovesOnlyStagedTemporaries) {
  for (const char* name :
       {"a.csv.tmp.Xy12Z9", "runs/t/b.yaml.tmp.000000", "keep.tmp.12345", "keep.tmp.ABCDE!",
        "runs/t/c.yaml", "ds.tmp.ABCDEF/imu.csv", "notes.txt.tmp.AAAAAA"}) {
    WriteFileAtomically(Path(name), "x");
  }
  fs::create_symlink(Path("keep.tmp.12345"), Path("link.tmp.QWERTY"));
  {
    const DirectoryLock lock(dir_.string());
    RecoverDirectory(lock, dir_.string(), {{"a.csv"}, {"keep"}}, {"runs"});
  }
  // notes.txt's staged naming is kept: it is not a file of the owner's sets.
  EXPECT_EQ(Entries(),
            (std::vector<std::string>{"ds.tmp.ABCDEF", "keep.tmp.12345", "keep.tmp.ABCDE!",
                                      "link.tmp.QWERTY", "notes.txt.tmp.AAAAAA", "runs"}));
  EXPECT_TRUE(fs::exists(Path("runs/t/c.yaml")));
  EXPECT_FALSE(fs::exists(Path("runs/t/b.yaml.tmp.000000")));
  EXPECT_TRUE(fs::exists(Path("ds.tmp.ABCDEF/imu.csv")));
}

TEST(StagedTemporaryTest, IsOatsNamingExactly) {
  EXPECT_TRUE(IsStagedTemporary("r.yaml.tmp.aZ09xY"));
  EXPECT_TRUE(IsStagedTemporary("r.yaml.tmp.aZ09xY", "r.yaml"));
  EXPECT_FALSE(IsStagedTemporary("r.yaml.tmp.aZ09xY", "s.yaml"));
  EXPECT_FALSE(IsStagedTemporary("r.yaml.tmp.aZ09x"));    // five characters
  EXPECT_FALSE(IsStagedTemporary("r.yaml.tmp.aZ09xYZ"));  // seven
  EXPECT_FALSE(IsStagedTemporary("r.yaml.tmp.aZ/9xY"));
  EXPECT_FALSE(IsStagedTemporary(".tmp.ABCDEF"));  // of no file
  EXPECT_FALSE(IsStagedTemporary("r.yaml.tmp.ABCDEF", "r"));
}

// Every hostile journal an adversarial pass found is refused by a reader and by the
// folder's owner alike, naming the journal, and nothing inside or outside the folder is
// renamed, replaced or read through.
class HostileJournalTest : public AtomicUnitTest {
 protected:
  void SetUp() override {
    AtomicUnitTest::SetUp();
    outside_ = dir_.string() + "_outside";  // each test's own, beside its folder
    fs::create_directories(outside_);
    WriteFileAtomically((outside_ / "f").string(), "data");
    WriteFileAtomically((outside_ / "f.tmp.ABCDEF").string(), "evil");
    WriteFileAtomically(Path("t.yaml"), "trajectory");
    WriteFileAtomically(Path("t.yaml.tmp.ABCDEF"), "staged");
  }
  void TearDown() override {
    fs::remove_all(outside_);
    AtomicUnitTest::TearDown();
  }
  // Every file below the folder and the outside folder with its contents (links as links).
  std::map<std::string, std::string> Snapshot() const {
    std::map<std::string, std::string> files;
    for (const fs::path& root : {dir_, outside_}) {
      for (const auto& entry : fs::recursive_directory_iterator(root)) {
        std::string what;
        if (entry.is_symlink()) {
          what = "-> " + fs::read_symlink(entry.path()).string();
        } else if (entry.is_regular_file() && entry.file_size() > 1000000) {
          what = "(" + std::to_string(entry.file_size()) + " bytes)";  // the sparse journal
        } else if (entry.is_regular_file()) {
          std::ifstream in(entry.path());
          what = std::string(std::istreambuf_iterator<char>(in), {});
        } else {
          what = "(other)";
        }
        files[entry.path().string()] = what;
      }
    }
    return files;
  }
  // Both ways in are refused, naming the journal, and change nothing.
  void ExpectRefused(const std::string& why) {
    const auto before = Snapshot();
    EXPECT_THAT(oat::testing::ErrorOf([&] { ReadFile(Path("t.yaml")); }),
                ::testing::AllOf(::testing::HasSubstr("journal '" + Path("t.yaml.commit")),
                                 ::testing::HasSubstr(why)));
    EXPECT_THAT(oat::testing::ErrorOf([&] {
                  const DirectoryLock lock(dir_.string());
                  RecoverDirectory(lock, dir_.string(), {{"t.yaml", "t.yaml.run.yaml"}}, {});
                }),
                ::testing::HasSubstr(why));
    EXPECT_EQ(Snapshot(), before);
  }
  fs::path outside_;
};

TEST_F(HostileJournalTest, AbsolutePathsElsewhere) {
  // The reproducer: a journal beside t.yaml that renames v/f.tmp.ABCDEF over v/f.
  WriteFileAtomically(Path("t.yaml.commit"),
                      Journal({{(outside_ / "f.tmp.ABCDEF").string(), (outside_ / "f").string()}}));
  ExpectRefused("outside its own folder");
}

TEST_F(HostileJournalTest, ParentFolderNames) {
  const std::string up = "../" + outside_.filename().string() + "/";
  WriteFileAtomically(Path("t.yaml.commit"), Journal({{up + "f.tmp.ABCDEF", up + "f"}}));
  ExpectRefused("outside its own folder");
  WriteFileAtomically(Path("t.yaml.commit"), Journal({{"..", "t.yaml"}}));
  ExpectRefused("outside its own folder");
}

TEST_F(HostileJournalTest, ARenameOfAnotherFile) {
  WriteFileAtomically(Path("victim"), "precious");
  WriteFileAtomically(Path("t.yaml.commit"), Journal({{"t.yaml.tmp.ABCDEF", "victim"}}));
  ExpectRefused("is not a staged temporary of 'victim'");
  WriteFileAtomically(Path("t.yaml.commit"), Journal({{"t.yaml", "victim"}}));
  ExpectRefused("is not a staged temporary");
}

// A journal of one result may not rename onto another file of the folder (the issue's
// second pass found out.json.commit renaming over the command's input t.yaml).
TEST_F(HostileJournalTest, ARenameOntoAFileOutsideItsSet) {
  WriteFileAtomically(Path("out.json.commit"), Journal({{"t.yaml.tmp.ABCDEF", "t.yaml"}}));
  const auto before = Snapshot();
  EXPECT_THAT(oat::testing::ErrorOf([&] {
                WriteFilesAtomically({{Path("out.json"), "{}"}, {Path("out.json.run.yaml"), "r"}});
              }),
              ::testing::HasSubstr("does not name the journal's own file first ('out.json')"));
  WriteFileAtomically(Path("out.json.commit"), Journal({{"out.json.tmp.ABCDEF", "out.json"},
                                                        {"t.yaml.tmp.ABCDEF", "t.yaml"}}));
  WriteFileAtomically(Path("out.json.tmp.ABCDEF"), "staged");
  EXPECT_THAT(oat::testing::ErrorOf([&] {
                WriteFilesAtomically({{Path("out.json"), "{}"}, {Path("out.json.run.yaml"), "r"}});
              }),
              ::testing::HasSubstr("renames onto 't.yaml', which is not a file of its set"));
  EXPECT_EQ(ReadFile(Path("t.yaml")), "trajectory");
}

TEST_F(HostileJournalTest, AStagedSymbolicLink) {
  fs::remove(Path("t.yaml.tmp.ABCDEF"));
  fs::create_symlink(outside_ / "f", Path("t.yaml.tmp.ABCDEF"));
  WriteFileAtomically(Path("t.yaml.commit"), Journal({{"t.yaml.tmp.ABCDEF", "t.yaml"}}));
  ExpectRefused("not a regular file");
}

TEST_F(HostileJournalTest, AStagedFolderOrATargetFolder) {
  fs::remove(Path("t.yaml.tmp.ABCDEF"));
  fs::create_directories(Path("t.yaml.tmp.ABCDEF/inner"));
  WriteFileAtomically(Path("t.yaml.commit"), Journal({{"t.yaml.tmp.ABCDEF", "t.yaml"}}));
  ExpectRefused("not a regular file");
  fs::create_directories(Path("empty"));
  WriteFileAtomically(Path("empty.tmp.ABCDEF"), "x");
  WriteFileAtomically(Path("t.yaml.commit"),
                      Journal({{"t.yaml.tmp.ZZZZZZ", "t.yaml"}, {"empty.tmp.ABCDEF", "empty"}}));
  ExpectRefused("is a folder");
}

TEST_F(HostileJournalTest, AJournalThatIsAFifoALinkOrAFolder) {
  ASSERT_EQ(::mkfifo(Path("t.yaml.commit").c_str(), 0644), 0);
  ExpectRefused("not a regular file");  // refused at once, not waited on
  fs::remove(Path("t.yaml.commit"));
  WriteFileAtomically((outside_ / "journal").string(), Journal({{"t.yaml.tmp.ABCDEF", "t.yaml"}}));
  fs::create_symlink(outside_ / "journal", Path("t.yaml.commit"));
  ExpectRefused("symbolic link");
  fs::remove(Path("t.yaml.commit"));
  fs::create_directories(Path("t.yaml.commit"));
  ExpectRefused("not a regular file");
}

TEST_F(HostileJournalTest, AHugeSparseJournalIsRefusedUnread) {
  { std::ofstream(Path("t.yaml.commit")) << "x"; }
  fs::resize_file(Path("t.yaml.commit"), 1ull << 30);  // 1 GB, sparse
  ExpectRefused("more than the 65536 this kind of file may hold");
}

TEST_F(HostileJournalTest, ACutOrForeignJournal) {
  std::string cut = Journal({{"t.yaml.tmp.ABCDEF", "t.yaml"}});
  cut.resize(cut.size() - 1);  // the last newline gone
  WriteFileAtomically(Path("t.yaml.commit"), cut);
  ExpectRefused("its last line is cut");
  WriteFileAtomically(Path("t.yaml.commit"), "t.yaml.tmp.ABCDEF\tt.yaml\n");  // no header
  ExpectRefused("is not an OAT commit journal");
  WriteFileAtomically(Path("t.yaml.commit"),
                      Journal({{"t.yaml.tmp.ABCDEF", "t.yaml"}, {"t.yaml.tmp.ABCDEF", "t.yaml"}}));
  ExpectRefused("twice");
}

TEST_F(AtomicUnitTest, AStagedFolderReplacesTheOldOneWholeOrNotAtAll) {
  const std::string folder = Path("ds");
  {
    StagedDirectory staged(folder, {"a.csv", "b.csv"});
    staged.Write("a.csv", "old a");
    staged.Write("b.csv", "old b");
    staged.Commit();
  }
  // A failure at the second file: the old folder as it was, no staging folder left.
  FailWriteAfterForTesting(1);
  EXPECT_THROW(
      {
        StagedDirectory staged(folder, {"a.csv", "b.csv"});
        staged.Write("a.csv", "new a");
        staged.Write("b.csv", "new b");
        staged.Commit();
      },
      Error);
  FailWriteAfterForTesting(-1);
  EXPECT_EQ(ReadFile(Path("ds/a.csv")), "old a");
  EXPECT_EQ(ReadFile(Path("ds/b.csv")), "old b");
  EXPECT_EQ(Entries(), std::vector<std::string>{"ds"});
  // A complete new folder replaces it; a file the new one lacks is gone with the old one.
  {
    StagedDirectory staged(folder, {"a.csv", "b.csv"});
    staged.Write("a.csv", "new a");
    staged.Commit();
  }
  EXPECT_EQ(ReadFile(Path("ds/a.csv")), "new a");
  EXPECT_FALSE(fs::exists(Path("ds/b.csv")));
  EXPECT_EQ(Entries(), std::vector<std::string>{"ds"});
}

TEST_F(AtomicUnitTest, AStagedFolderNeverReplacesAFolderOfTheUsers) {
  fs::create_directories(Path("mine"));
  WriteFileAtomically(Path("mine/thesis.tex"), "years of work");
  EXPECT_THAT(oat::testing::ErrorOf([&] { StagedDirectory(Path("mine"), {"a.csv"}); }),
              ::testing::HasSubstr("holds 'thesis.tex'"));
  WriteFileAtomically(Path("file"), "x");
  EXPECT_THAT(oat::testing::ErrorOf([&] { StagedDirectory(Path("file"), {"a.csv"}); }),
              ::testing::HasSubstr("is not a directory"));
  EXPECT_EQ(ReadFile(Path("mine/thesis.tex")), "years of work");
}

TEST_F(AtomicUnitTest, ADirectoryLockIsExclusiveAndReleasedWithItsHolder) {
  // Another process (util-linux flock(1), an independent client of the same lock) is
  // refused while this one holds it, and gets it once this one lets go.
  const std::string other = "flock -n '" + Path("exp") + "' true";
  {
    const DirectoryLock lock(Path("exp"));
    EXPECT_NE(std::system(other.c_str()), 0);
  }
  EXPECT_EQ(std::system(other.c_str()), 0);
}

// A command holds the lock around a library call that takes it too: within one process
// the locks share, and the directory stays held until the last one goes.
TEST_F(AtomicUnitTest, LocksOfOneProcessShareTheDirectory) {
  auto outer = std::make_unique<DirectoryLock>(Path("exp"));
  {
    const DirectoryLock inner(Path("exp") + "/.");  // the same directory, named otherwise
  }
  int fd = ::open(Path("exp").c_str(), O_RDONLY | O_DIRECTORY);
  ASSERT_GE(fd, 0);
  EXPECT_NE(::flock(fd, LOCK_EX | LOCK_NB), 0);  // still held by `outer`
  outer.reset();
  EXPECT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);  // released with the last sharer
  ::close(fd);
}

// Two threads of one process are excluded as two processes are: flock alone shares a
// directory between them, the registry beside it does not.
TEST_F(AtomicUnitTest, AnotherThreadIsRefusedADirectoryThisOneHolds) {
  const DirectoryLock lock(Path("exp"));
  std::string error;
  std::thread other([&] { error = oat::testing::ErrorOf([&] { DirectoryLock(Path("exp")); }); });
  other.join();
  EXPECT_THAT(error, ::testing::HasSubstr("in use by another thread of this process"));
  // The holder's own writes into it are covered by its lock (no wait on itself).
  WriteFilesAtomically({{Path("exp/r.md"), "report"}, {Path("exp/s.csv"), "summary"}});
  EXPECT_EQ(ReadFile(Path("exp/r.md")), "report");
}

// A rename would replace a FIFO, a device (a copy of /dev/null here) or what /dev/stdout
// leads to: none is written.
TEST_F(AtomicUnitTest, NoWriteReplacesAFifoADeviceOrAPathBelowDev) {
  ASSERT_EQ(::mkfifo(Path("fifo").c_str(), 0644), 0);
  EXPECT_THAT(oat::testing::ErrorOf([&] { WriteFileAtomically(Path("fifo"), "x"); }),
              ::testing::HasSubstr("is a FIFO, not a regular file; not replaced"));
  EXPECT_THAT(oat::testing::ErrorOf([&] { ResolvePath(Path("fifo"), "-o"); }),
              ::testing::HasSubstr("is a FIFO"));
  for (const char* path : {"/dev/stdout", "/dev/null", "/proc/self/fd/1"}) {
    EXPECT_THAT(oat::testing::ErrorOf([&] { ResolvePath(path, "-o"); }),
                ::testing::HasSubstr("below /dev or /proc"))
        << path;
    EXPECT_THAT(oat::testing::ErrorOf([&] { WriteFileAtomically(path, "x"); }),
                ::testing::HasSubstr("below /dev or /proc"))
        << path;
  }
  EXPECT_TRUE(fs::is_fifo(Path("fifo")));
}

TEST_F(AtomicUnitTest, ASetLiesInOneFolder) {
  EXPECT_THAT(oat::testing::ErrorOf([&] {
                WriteFilesAtomically({{Path("a/r.yaml"), "x"}, {Path("b/r.yaml.run.yaml"), "y"}});
              }),
              ::testing::HasSubstr("lies in one folder"));
}

TEST_F(AtomicUnitTest, APathWithANulByteIsRefusedAndShownEscaped) {
  const std::string bad = Path("ds") + std::string("\0/../../x", 9);
  for (const auto& attempt : std::vector<std::function<void()>>{
           [&] { ReadFile(bad); }, [&] { WriteFileAtomically(bad, "x"); },
           [&] {
             WriteFilesAtomically({{bad, "x"}, {bad + ".run.yaml", "y"}});
           },
           [&] { StagedDirectory(bad, {"a.csv"}); }, [&] { DirectoryLock{bad}; }}) {
    EXPECT_THAT(oat::testing::ErrorOf(attempt),
                ::testing::HasSubstr("ds\\x00/../../x': the path holds a NUL byte"));
  }
  EXPECT_EQ(Entries(), std::vector<std::string>{});
}

TEST_F(AtomicUnitTest, ResolvedPathsAreWhatIsWritten) {
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  EXPECT_EQ(ResolvePath("X/none/../ds", "-o"), "X/ds");
  EXPECT_EQ(ResolvePath("./a//b.yaml", "-o"), "a/b.yaml");
  fs::create_directories("real");
  fs::create_symlink("real", "link");
  EXPECT_EQ(ResolvePath("link/out.csv", "-o"), "real/out.csv");
  EXPECT_EQ(ResolvePath("/abs/x", "-o"), "/abs/x");
  EXPECT_THAT(oat::testing::ErrorOf([] { ResolvePath("", "-o"); }),
              ::testing::HasSubstr("-o: the path is empty"));
  fs::current_path(cwd);
}

// An output naming an input is refused, however it is spelled, before anything is written.
TEST_F(AtomicUnitTest, AnOutputThatIsAnInputIsRefused) {
  WriteFileAtomically(Path("t.yaml"), "trajectory");
  fs::create_directories(Path("ds"));
  WriteFileAtomically(Path("ds/imu.csv"), "imu");
  fs::create_hard_link(Path("t.yaml"), Path("hard.yaml"));
  fs::create_symlink(Path("t.yaml"), Path("soft.yaml"));
  const std::vector<CommandPath> inputs{{"trajectory", Path("t.yaml")},
                                        {"dataset", Path("ds"), true}};
  const auto refused = [&](const std::string& output, bool folder = false) {
    return oat::testing::ErrorOf([&] {
      CheckOutputsAreNotInputs(inputs, {{"-o", output, folder}});
    });
  };
  EXPECT_THAT(refused(Path("t.yaml")),
              ::testing::HasSubstr("is the same file as the input trajectory"));
  EXPECT_THAT(refused(Path("ds/../t.yaml")), ::testing::HasSubstr("same file"));
  EXPECT_THAT(refused(Path("hard.yaml")), ::testing::HasSubstr("same file"));
  EXPECT_THAT(refused(Path("soft.yaml")), ::testing::HasSubstr("same file"));
  EXPECT_THAT(refused(Path("ds/imu.csv")), ::testing::HasSubstr("lies inside the input dataset"));
  EXPECT_THAT(refused(Path("ds/new.csv")), ::testing::HasSubstr("lies inside"));
  EXPECT_THAT(refused(dir_.string(), true), ::testing::HasSubstr("would replace the folder"));
  EXPECT_NO_THROW(CheckOutputsAreNotInputs(inputs, {{"-o", Path("out.csv")}}));
  EXPECT_NO_THROW(CheckOutputsAreNotInputs(inputs, {{"-o", Path("ds2"), true}}));
  EXPECT_THAT(oat::testing::ErrorOf([&] {
                CheckOutputsAreNotInputs({}, {{"-o", Path("a.csv")}, {"--tum", Path("a.csv")}});
              }),
              ::testing::HasSubstr("the output -o"));
}

TEST_F(AtomicUnitTest, ADirectoryInAFilesPlaceIsRefusedBeforeAnythingIsStaged) {
  fs::create_directories(Path("tum"));
  EXPECT_THAT(oat::testing::ErrorOf([&] {
                WriteFilesAtomically({{Path("s.csv"), "samples"}, {Path("tum"), "poses"}});
              }),
              ::testing::HasSubstr("is a directory"));
  EXPECT_EQ(Entries(), std::vector<std::string>{"tum"});
}

}  // namespace
}  // namespace oat
