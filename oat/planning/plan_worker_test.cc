#include "oat/planning/plan_worker.h"

#include <gtest/gtest.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <bit>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <thread>
#include <vector>

#include "oat/planning/test_plans.h"

namespace oat {
namespace {

using testing::Initial;
using testing::Rig;

PlannerOptions Options(PlannerMethod method) {
  PlannerOptions options;
  options.method = method;
  options.solver.max_iterations = 15;  // a few seconds under the sanitizers
  return options;
}

std::uint64_t Bits(double x) { return std::bit_cast<std::uint64_t>(x); }

/// Equal bit for bit, but for the solver's wall time.
void ExpectIdentical(const PlanResult& a, const PlanResult& b) {
  EXPECT_EQ(a.trajectory.order(), b.trajectory.order());
  EXPECT_EQ(Bits(a.trajectory.t0()), Bits(b.trajectory.t0()));
  EXPECT_EQ(Bits(a.trajectory.knot_spacing()), Bits(b.trajectory.knot_spacing()));
  ASSERT_EQ(a.trajectory.num_control_points(), b.trajectory.num_control_points());
  for (Eigen::Index i = 0; i < a.trajectory.control_points().size(); ++i) {
    EXPECT_EQ(Bits(a.trajectory.control_points().data()[i]),
              Bits(b.trajectory.control_points().data()[i]))
        << "control point coefficient " << i;
  }
  EXPECT_EQ(a.solver.status, b.solver.status);
  EXPECT_EQ(a.solver.ipopt_status, b.solver.ipopt_status);
  EXPECT_EQ(a.solver.iterations, b.solver.iterations);
  EXPECT_EQ(a.solver.evaluations, b.solver.evaluations);
  EXPECT_EQ(a.solver.failed_evaluations, b.solver.failed_evaluations);
  EXPECT_EQ(Bits(a.solver.objective_initial), Bits(b.solver.objective_initial));
  EXPECT_EQ(Bits(a.solver.objective_final), Bits(b.solver.objective_final));
  EXPECT_EQ(Bits(a.solver.max_violation), Bits(b.solver.max_violation));
  EXPECT_EQ(a.solver.returned_best_feasible, b.solver.returned_best_feasible);
  EXPECT_EQ(Bits(a.metric_initial), Bits(b.metric_initial));
  EXPECT_EQ(Bits(a.metric_final), Bits(b.metric_final));
  EXPECT_EQ(Bits(a.acceleration_initial), Bits(b.acceleration_initial));
  EXPECT_EQ(Bits(a.acceleration_final), Bits(b.acceleration_final));
  EXPECT_EQ(Bits(a.constraints.velocity), Bits(b.constraints.velocity));
  EXPECT_EQ(Bits(a.constraints.acceleration), Bits(b.constraints.acceleration));
  EXPECT_EQ(Bits(a.constraints.start), Bits(b.constraints.start));
  EXPECT_EQ(Bits(a.constraints.end), Bits(b.constraints.end));
  EXPECT_EQ(a.constraints.worst, b.constraints.worst);
}

int OpenDescriptors() {
  int n = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator("/proc/self/fd")) {
    ++n;
  }
  return n;
}

TEST(PlanWorkerTest, ReturnsTheInProcessResultBitForBit) {
  for (const PlannerMethod method :
       {PlannerMethod::kDeterministic, PlannerMethod::kMinimumAcceleration}) {
    SCOPED_TRACE(PlannerMethodName(method));
    const PlannerOptions options = Options(method);
    const FlatTrajectory<double> initial = Initial(3);
    const PlanResult in_process = PlanTrajectory(options, initial, Rig());
    const PlanResult in_worker = PlanTrajectoryInWorker(options, initial, Rig());
    EXPECT_GT(in_worker.solver.iterations, 0);
    EXPECT_FALSE(in_worker.constraints.worst.empty());
    ExpectIdentical(in_process, in_worker);
  }
}

TEST(PlanWorkerTest, PlannerErrorsKeepTheirMessage) {
  const auto message = [](const auto& plan, const PlannerOptions& options) {
    try {
      plan(options, Initial(3), Rig(), sensor::PriorStdDevs{});
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  PlannerOptions invalid;
  invalid.solver.tolerance = -1.0;  // refused by PlannerOptions::Validate
  PlannerOptions infeasible;
  infeasible.limits.v_max = Eigen::Vector4d::Constant(0.05);  // refused by the problem
  for (const PlannerOptions& options : {invalid, infeasible}) {
    const std::string in_process = message(
        [](auto&&... a) { return PlanTrajectory(std::forward<decltype(a)>(a)...); }, options);
    EXPECT_NE(in_process, "no error");
    EXPECT_EQ(message(PlanTrajectoryInWorker, options), in_process);
  }
}

/// Forks a process that kills the next other child of this (single-threaded) process, and
/// exits with 0 once it has, 1 if none appeared within 20 s.
pid_t ForkKillerOfNextChild() {
  const pid_t parent = ::getpid();
  const pid_t killer = ::fork();
  if (killer != 0) return killer;
  const std::string children =
      "/proc/" + std::to_string(parent) + "/task/" + std::to_string(parent) + "/children";
  for (int i = 0; i < 20000; ++i) {
    std::ifstream in(children);
    for (pid_t pid = 0; in >> pid;) {
      if (pid != ::getpid()) {
        ::kill(pid, SIGKILL);
        ::_exit(0);
      }
    }
    ::usleep(1000);
  }
  ::_exit(1);
}

// Sanitizer builds plan in-process once a thread exists: these two need a real worker and
// keep the test process single-threaded.
TEST(PlanWorkerTest, AKilledWorkerFailsItsPlanOnly) {
  if (!PlanInWorkerForks()) GTEST_SKIP() << "no workers in this process (plan_worker.h)";
  PlannerOptions options;
  options.method = PlannerMethod::kStochastic;  // seconds: long enough to be killed
  const pid_t killer = ForkKillerOfNextChild();
  std::string error = "no error";
  try {
    PlanTrajectoryInWorker(options, Initial(3), Rig());
  } catch (const Error& e) {
    error = e.what();
  }
  int status = 0;
  ASSERT_EQ(::waitpid(killer, &status, 0), killer);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the killer found no worker";
  EXPECT_EQ(error, "planning worker died with signal " + std::to_string(SIGKILL));
  // The next plan is not affected.
  const PlannerOptions mma = Options(PlannerMethod::kMinimumAcceleration);
  ExpectIdentical(PlanTrajectory(mma, Initial(4), Rig()),
                  PlanTrajectoryInWorker(mma, Initial(4), Rig()));
}

TEST(PlanWorkerTest, InterruptedReadsAreRetried) {
  if (!PlanInWorkerForks()) GTEST_SKIP() << "no workers in this process (plan_worker.h)";
  const PlannerOptions options = Options(PlannerMethod::kDeterministic);
  const PlanResult expected = PlanTrajectory(options, Initial(3), Rig());
  // SIGALRM every millisecond, without SA_RESTART: the blocking read() fails with EINTR.
  static std::atomic<int> alarms{0};
  struct sigaction action = {}, old_action = {};
  action.sa_handler = [](int) { ++alarms; };
  sigemptyset(&action.sa_mask);
  ASSERT_EQ(::sigaction(SIGALRM, &action, &old_action), 0);
  const itimerval every_ms{{0, 1000}, {0, 1000}}, off{};
  ::setitimer(ITIMER_REAL, &every_ms, nullptr);
  std::optional<PlanResult> result;
  std::string error;
  try {
    result = PlanTrajectoryInWorker(options, Initial(3), Rig());
  } catch (const std::exception& e) {
    error = e.what();
  }
  ::setitimer(ITIMER_REAL, &off, nullptr);
  ::sigaction(SIGALRM, &old_action, nullptr);
  EXPECT_GT(alarms.load(), 10);
  ASSERT_TRUE(result) << error;
  ExpectIdentical(expected, *result);
}

// Last: it starts threads (with AddressSanitizer the plans are then made in-process).
TEST(PlanWorkerTest, ConcurrentCallersEachGetTheirInProcessResult) {
  const std::vector<std::pair<PlannerMethod, std::uint64_t>> cases = {
      {PlannerMethod::kDeterministic, 3},
      {PlannerMethod::kMinimumAcceleration, 4},
      {PlannerMethod::kDeterministic, 5},
      {PlannerMethod::kMinimumAcceleration, 6}};
  std::vector<PlanResult> expected;
  for (const auto& [method, seed] : cases) {
    expected.push_back(PlanTrajectory(Options(method), Initial(seed), Rig()));
  }
  const int descriptors = OpenDescriptors();
  std::vector<std::optional<PlanResult>> results(cases.size());
  std::vector<std::string> errors(cases.size());
  std::vector<std::thread> threads;
  for (size_t i = 0; i < cases.size(); ++i) {
    threads.emplace_back([&, i] {
      try {
        results[i] =
            PlanTrajectoryInWorker(Options(cases[i].first), Initial(cases[i].second), Rig());
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE("case " + std::to_string(i));
    ASSERT_TRUE(results[i]) << errors[i];
    ExpectIdentical(expected[i], *results[i]);
  }
  // Every pipe closed, every worker reaped.
  EXPECT_EQ(OpenDescriptors(), descriptors);
  errno = 0;
  EXPECT_EQ(::waitpid(-1, nullptr, WNOHANG), -1);
  EXPECT_EQ(errno, ECHILD);
}

}  // namespace
}  // namespace oat
