#include "oat/planning/plan_worker.h"

#include <fcntl.h>
#include <stdio_ext.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>

#include "oat/common/error.h"

// AddressSanitizer's allocator is not fork-safe in a process with threads (plan_worker.h).
#if defined(__SANITIZE_ADDRESS__)
#define OAT_FORK_NEEDS_ONE_THREAD 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OAT_FORK_NEEDS_ONE_THREAD 1
#endif
#endif
#if defined(OAT_FORK_NEEDS_ONE_THREAD) && defined(__GLIBC__)
#include <sys/single_threaded.h>
#endif

namespace oat {
namespace {

// The message: a tag byte; for kResult then the PlanResult's fields in declaration order as
// raw bytes — numbers std::memcpy'd in this machine's representation, a string as its
// uint64 length and its bytes, the trajectory as order, t0, knot spacing, the number of
// control points and the control points column by column — and for kError the message.
constexpr char kResult = 'R', kError = 'E';

class Encoder {
 public:
  template <typename T>
  requires std::is_arithmetic_v<T>
  void operator()(const T& value) {
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void operator()(const SolverStatus& status) { (*this)(static_cast<std::int32_t>(status)); }
  void operator()(const std::string& text) {
    (*this)(static_cast<std::uint64_t>(text.size()));
    bytes_ += text;
  }
  void operator()(const FlatTrajectory<double>& trajectory) {
    (*this)(static_cast<std::int32_t>(trajectory.order()));
    (*this)(trajectory.t0());
    (*this)(trajectory.knot_spacing());
    const Eigen::Matrix4Xd& points = trajectory.control_points();
    (*this)(static_cast<std::int64_t>(points.cols()));
    bytes_.append(reinterpret_cast<const char*>(points.data()),
                  sizeof(double) * static_cast<size_t>(points.size()));
  }
  std::string Take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

/// Reads what Encoder wrote. Running out of bytes makes it truncated(), a value no Encoder
/// writes malformed(); either stops it (every later read leaves its argument as it was).
class Decoder {
 public:
  explicit Decoder(std::string_view bytes) : bytes_(bytes) {}

  template <typename T>
  requires std::is_arithmetic_v<T>
  void operator()(T& value) {
    if (const char* p = Take(sizeof(T))) std::memcpy(&value, p, sizeof(T));
  }
  void operator()(bool& value) {
    static_assert(sizeof(bool) == 1);
    std::uint8_t byte = 0;
    (*this)(byte);
    Require(byte <= 1);
    value = byte == 1;
  }
  void operator()(SolverStatus& status) {
    std::int32_t value = 0;
    (*this)(value);
    Require(value >= static_cast<std::int32_t>(SolverStatus::kConverged) &&
            value <= static_cast<std::int32_t>(SolverStatus::kError));
    if (ok()) status = static_cast<SolverStatus>(value);
  }
  void operator()(std::string& text) {
    std::uint64_t size = 0;
    (*this)(size);
    if (size > bytes_.size()) size = bytes_.size() + 1;  // truncated; never a huge allocation
    if (const char* p = Take(static_cast<size_t>(size))) text.assign(p, static_cast<size_t>(size));
  }
  /// The trajectory, or nullopt if its fields are cut short or do not make one.
  std::optional<FlatTrajectory<double>> Trajectory() {
    std::int32_t order = 0;
    double t0 = 0, knot_spacing = 0;
    std::int64_t count = 0;
    (*this)(order);
    (*this)(t0);
    (*this)(knot_spacing);
    (*this)(count);
    Require(count >= 0);
    if (!ok()) return std::nullopt;
    if (static_cast<std::uint64_t>(count) > bytes_.size() / (4 * sizeof(double))) {
      truncated_ = true;
      return std::nullopt;
    }
    Eigen::Matrix4Xd points(4, count);
    const size_t size = sizeof(double) * static_cast<size_t>(points.size());
    if (size > 0) std::memcpy(points.data(), Take(size), size);
    try {
      return FlatTrajectory<double>(order, t0, knot_spacing, std::move(points));
    } catch (const Error&) {  // PlanTrajectory never returns one it could not build
      Require(false);
      return std::nullopt;
    }
  }

  bool ok() const { return !truncated_ && !malformed_; }
  bool truncated() const { return truncated_; }
  /// A malformed value, or bytes after the end of the message.
  bool malformed() const { return malformed_ || (!truncated_ && !bytes_.empty()); }

 private:
  const char* Take(size_t size) {
    if (!ok()) return nullptr;
    if (size > bytes_.size()) {
      truncated_ = true;
      return nullptr;
    }
    const char* p = bytes_.data();
    bytes_.remove_prefix(size);
    return p;
  }
  void Require(bool condition) {
    if (ok() && !condition) malformed_ = true;
  }

  std::string_view bytes_;
  bool truncated_ = false, malformed_ = false;
};

// PlanResult's fields after its trajectory, for Encoder and Decoder alike: its field list
// (PlanResult::Serialize), every field in order, those left out of the file too.
template <typename Io>
class Transfer {
 public:
  explicit Transfer(Io* io) : io_(io) {}
  template <typename T, typename... C>
  void Visit(std::string_view, T* value, const C&...) {
    if constexpr (Serializable<T>) {
      value->Serialize(this);
    } else {
      (*io_)(*value);
    }
  }
  template <typename F>
  void Group(std::string_view, F&& fill) {
    fill(this);
  }

 private:
  Io* io_;
};

template <typename Io>
void TransferAllButTrajectory(Io& io, const PlanResult& result) {
  Transfer<Io> transfer(&io);
  const_cast<PlanResult&>(result).Serialize(&transfer);
}

/// PlanTrajectory's result, or its error's message, encoded. Throws what PlanTrajectory
/// throws that is not a std::exception, and std::bad_alloc.
std::string PlanMessage(const PlannerOptions& options, const FlatTrajectory<double>& initial,
                        const sensor::Calibration& rig, const sensor::PriorStdDevs& prior) {
  Encoder encoder;
  try {
    const PlanResult result = PlanTrajectory(options, initial, rig, prior);
    encoder(kResult);
    encoder(result.trajectory);
    TransferAllButTrajectory(encoder, result);
  } catch (const std::exception& e) {
    encoder = Encoder();
    encoder(kError);
    encoder(std::string(e.what()));
  }
  return encoder.Take();
}

/// The result PlanMessage encoded; throws Error with the message of an error it encoded,
/// or naming what is wrong with `bytes`.
PlanResult ReadPlanMessage(const std::string& bytes) {
  Decoder decoder(bytes);
  char tag = 0;
  decoder(tag);
  if (decoder.ok() && tag == kError) {
    std::string message;
    decoder(message);
    if (decoder.ok() && !decoder.malformed()) throw Error(message);
  } else if (decoder.ok() && tag == kResult) {
    if (std::optional<FlatTrajectory<double>> trajectory = decoder.Trajectory()) {
      PlanResult result{std::move(*trajectory), {}, 0, 0, 0, 0, 0, 0, {}};
      TransferAllButTrajectory(decoder, result);
      if (decoder.ok() && !decoder.malformed()) return result;
    }
  }
  throw Error(std::string("planning worker sent a ") +
              (decoder.truncated() ? "truncated" : "malformed") + " result (" +
              std::to_string(bytes.size()) + " bytes)");
}

#ifdef OAT_FORK_NEEDS_ONE_THREAD
std::mutex in_process_mutex;  // constant-initialised: no guard a fork could inherit taken

PlanResult PlanInThisProcess(const PlannerOptions& options, const FlatTrajectory<double>& initial,
                             const sensor::Calibration& rig, const sensor::PriorStdDevs& prior) {
  std::string bytes;
  {
    const std::lock_guard<std::mutex> lock(in_process_mutex);  // MUMPS: one plan at a time
    bytes = PlanMessage(options, initial, rig, prior);
  }
  return ReadPlanMessage(bytes);
}
#endif

std::string ErrnoText(int error) { return std::generic_category().message(error); }

/// Owns a file descriptor.
class Descriptor {
 public:
  explicit Descriptor(int fd) : fd_(fd) {}
  Descriptor(Descriptor&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  ~Descriptor() { Close(); }
  int get() const { return fd_; }
  void Close() {
    if (fd_ >= 0) ::close(fd_);  // Linux frees the descriptor even on EINTR: no retry
    fd_ = -1;
  }

 private:
  int fd_;
};

/// Closes every descriptor from 3 on but `keep`.
void CloseInheritedDescriptors(int keep) {
#if defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 34))
  const auto close_from_to = [](unsigned low, unsigned high) {
    return low > high || ::close_range(low, high, 0) == 0;
  };
  const unsigned k = keep < 3 ? 2u : static_cast<unsigned>(keep);
  if (close_from_to(3, k - 1) && close_from_to(k + 1, UINT_MAX)) return;
#endif
  const long open_max = ::sysconf(_SC_OPEN_MAX);  // no close_range
  for (long fd = 3; fd < (open_max > 0 ? open_max : 1024); ++fd) {
    if (fd != keep) ::close(static_cast<int>(fd));
  }
}

/// Writes all of `bytes`; false on an error (the parent stopped reading).
bool WriteAll(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    bytes.remove_prefix(static_cast<size_t>(n));
  }
  return true;
}

/// The child: plans, writes the result or the error into `fd` and leaves, never returning
/// and running nothing of the parent's. Exit status 1: the write failed (the parent stopped
/// reading); 2: PlanMessage threw.
[[noreturn]] void RunWorker(int fd, const PlannerOptions& options,
                            const FlatTrajectory<double>& initial, const sensor::Calibration& rig,
                            const sensor::PriorStdDevs& prior) noexcept {
  CloseInheritedDescriptors(fd);
  __fpurge(stdout);  // the parent's unwritten output is the parent's to write
  int code = 2;
  try {
    code = WriteAll(fd, PlanMessage(options, initial, rig, prior)) ? 0 : 1;
  } catch (...) {
  }
  std::fflush(stdout);  // Ipopt's log at print_level > 0
  ::_exit(code);
}

/// A started worker and the read end of its pipe. Read() then Wait(); on a path that skips
/// Wait() (an exception) the destructor closes the pipe, kills the worker and reaps it.
class Worker {
 public:
  Worker(pid_t pid, Descriptor pipe) noexcept : pid_(pid), pipe_(std::move(pipe)) {}
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;
  ~Worker() {
    pipe_.Close();
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      Reap();
    }
  }

  /// Everything the worker writes, up to its end (the worker's exit).
  std::string Read() {
    std::string bytes(4096, '\0');
    size_t used = 0;
    for (;;) {
      if (used == bytes.size()) bytes.resize(2 * bytes.size());
      const ssize_t n = ::read(pipe_.get(), bytes.data() + used, bytes.size() - used);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) throw Error("planning worker: reading its result: " + ErrnoText(errno));
      if (n == 0) break;
      used += static_cast<size_t>(n);
    }
    pipe_.Close();
    bytes.resize(used);
    return bytes;
  }

  /// The worker's wait status.
  int Wait() {
    const int status = Reap();
    pid_ = -1;
    if (status == -1) throw Error("planning worker: waitpid: " + ErrnoText(errno));
    return status;
  }

 private:
  int Reap() const {
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0) {
      if (errno != EINTR) return -1;
    }
    return status;
  }

  pid_t pid_;
  Descriptor pipe_;
};

}  // namespace

bool PlanInWorkerForks() {
#ifndef OAT_FORK_NEEDS_ONE_THREAD
  return true;
#elif defined(__GLIBC__)
  return __libc_single_threaded != 0;  // true until the process starts its first thread
#else
  return false;
#endif
}

PlanResult PlanTrajectoryInWorker(const PlannerOptions& options,
                                  const FlatTrajectory<double>& initial,
                                  const sensor::Calibration& rig,
                                  const sensor::PriorStdDevs& prior) {
#ifdef OAT_FORK_NEEDS_ONE_THREAD
  if (!PlanInWorkerForks()) return PlanInThisProcess(options, initial, rig, prior);
#endif
  // Eigen's cache sizes are a function-local static: initialised here (after any other
  // thread doing so), the child never finds its guard taken (plan_worker.h).
  (void)Eigen::l1CacheSize();

  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    throw Error("planning worker: pipe failed: " + ErrnoText(errno));
  Descriptor read_end(fds[0]), write_end(fds[1]);
  const pid_t pid = ::fork();
  if (pid < 0) throw Error("planning worker: fork failed: " + ErrnoText(errno));
  if (pid == 0) RunWorker(write_end.get(), options, initial, rig, prior);
  Worker worker(pid, std::move(read_end));
  write_end.Close();  // the worker's copy is then the only one: its exit ends the read
  const std::string bytes = worker.Read();
  const int status = worker.Wait();

  if (WIFSIGNALED(status)) {
    throw Error("planning worker died with signal " + std::to_string(WTERMSIG(status)));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw Error("planning worker exited with status " +
                std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : status));
  }
  return ReadPlanMessage(bytes);
}

}  // namespace oat
