#pragma once

/// PlanTrajectory in a worker process of its own, so that several plans can run at once.
///
/// Why processes: Ipopt's linear solver, MUMPS as Debian packages it (the sequential
/// libmumps-seq), is not thread-safe, so two threads must never be inside Ipopt at the same
/// time. A process has its own copy of every global: each worker runs its own Ipopt and
/// MUMPS, and plans run on every core.
///
///     const oat::PlanResult plan = oat::PlanTrajectoryInWorker(options, initial, rig, prior);
///
/// The result is PlanTrajectory's bit for bit (the child makes that very call on the same
/// in-memory arguments, and every field comes back as raw bytes) but for solver.wall_time,
/// which the child measures, and Ipopt's max_cpu_time counts the worker's CPU time only.
/// PlanTrajectory's errors come back as Error with the same message. Any number of threads
/// may call this at once; what must not run beside it is PlanTrajectory itself in another
/// thread of this process (MUMPS, and the fork below).
///
/// How: fork(); the child calls PlanTrajectory, writes the result (or the error's message)
/// into a pipe and leaves with _exit, running no atexit handler, destructor or stdio flush
/// of the parent's state; the parent reads the pipe to its end and reaps the child.
///
/// Fork safety. After fork() in a multithreaded process the child has one thread, and any
/// lock another thread held at that moment stays locked for ever: the child may only use
/// what nobody else could have been in the middle of. The child runs PlanTrajectory — oat's
/// planning, objective, observability, model, trajectory and spline code, Eigen, Ipopt,
/// MUMPS, reference BLAS/LAPACK and the gfortran runtime — and this file's encoding, and
/// nothing else: no TBB, no logging, no yaml-cpp, no MuJoCo; the only files it opens are
/// Ipopt's (ipopt.opt in the working directory, solver.output_file). What that needs:
///   - malloc and stdio: glibc's fork (2.34 and later) takes every malloc arena lock and
///     the stdio list lock before forking and resets them, every FILE's lock and the
///     dynamic loader's lock in the child;
///   - exceptions (PlanTrajectory's errors, Ipopt's internal ones): the unwinder finds
///     frames with glibc's lock-free _dl_find_object (GCC 12 and later, glibc 2.35 and
///     later);
///   - function-local statics: one that another thread was initialising at the fork keeps
///     its guard "in progress" for ever. oat's code that PlanTrajectory runs has none (but a
///     constant-initialised name table); Eigen's cache sizes (the blocking of its matrix
///     products, which the parent's threads use too) are initialised in the parent before
///     every fork; Ipopt's, MUMPS's and gfortran's are only used in workers, or in-process
///     with nothing beside them;
///   - no threads of other libraries in the child's way: no thread of the parent runs
///     Ipopt or MUMPS, reference BLAS has no threads (OpenBLAS's pthreads build, if
///     installed instead, shuts its pool down before a fork), Eigen runs without OpenMP.
/// The child also closes every inherited descriptor but 0–2 and its pipe (so that another
/// thread's worker never holds this one's pipe open), and discards the unwritten stdout
/// buffer it inherited (the parent's to write), flushing only its own output (Ipopt's log
/// at print_level > 0).
///
/// AddressSanitizer is the exception. GCC 12's ASan replaces malloc and does not take its
/// allocator's locks around fork() as glibc's malloc does, so a worker forked while another
/// thread is inside ASan's allocator can wait for one of its locks for ever (the
/// concurrency test did). Built with ASan, a process that has started a thread therefore
/// plans in-process instead — one plan at a time, through the same encoding of the result —
/// and forks only while it is single-threaded (PlanInWorkerForks).
///
/// POSIX only: fork, pipes, waitpid, and glibc's (or musl's) __fpurge; close_range where
/// glibc has it.

#include "oat/planning/planner.h"

namespace oat {

/// PlanTrajectory(options, initial, rig, prior), run in a forked child process. Throws
/// Error with PlanTrajectory's message when that throws, and Error("planning worker …")
/// when the worker cannot be started or fails (killed by a signal, a non-zero exit, a
/// truncated or malformed result).
PlanResult PlanTrajectoryInWorker(const PlannerOptions& options,
                                  const FlatTrajectory<double>& initial,
                                  const sensor::Calibration& rig,
                                  const sensor::PriorStdDevs& prior = {});

/// Whether PlanTrajectoryInWorker would fork a worker now: always, but under
/// AddressSanitizer only until the process starts its first thread (see above).
bool PlanInWorkerForks();

}  // namespace oat
