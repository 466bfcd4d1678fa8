#pragma once
// A pool of MPI ranks for independent jobs: rank 0 hands out jobs (opaque text) one at a time to
// whichever rank is free and collects their results as messages, so no shared file system is
// needed; the other ranks compute them. One implementation serves `calibrate` (a job is one DEM
// evaluation) and the experiments' studies (a job is one of their independent cases).
//
// MPI is only started when the process was launched by an MPI launcher (mpirun, mpiexec, srun
// with PMI/PMIx): a plain `calibrate sand.json` never touches MPI and stays the serial program.
// Without MPI in the build (GRAINFIT_MPI off) the pool is always a pool of one. This header
// includes no MPI header, so the serial build and its users need none.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace grainfit::calibrate {

class MpiPool {
 public:
  /// Computes one job; runs on a worker rank. Must not throw: a failure is part of its result.
  using Handler = std::function<std::string(const std::string& job)>;
  /// Called on rank 0 as each job's result arrives: (job index, its result).
  using OnDone = std::function<void(std::size_t, const std::string&)>;

  /// Starts MPI if this process was launched by an MPI launcher; else a pool of one.
  MpiPool(int* argc, char*** argv);
  /// Rank 0: releases the workers if open() was called. Every rank: finalises MPI.
  ~MpiPool();
  MpiPool(const MpiPool&) = delete;
  MpiPool& operator=(const MpiPool&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  /// More than one rank: jobs go to workers (ranks 1..size-1); otherwise rank 0 computes.
  bool distributed() const { return size_ > 1; }
  /// Whether the build has MPI at all (for messages).
  static bool built_with_mpi();
  /// True when an MPI launcher started this process (environment of mpirun, srun, ...).
  static bool launched_by_mpi();

  /// Every rank: rank 0's `ok`, so that all ranks take its decision (MPI_Bcast); without MPI, ok.
  bool agree(bool ok);
  /// Ranks 1..size-1 run f one after another, in rank order (rank 0 waits with them): for steps
  /// that must not run concurrently on a shared file system, e.g. the config's output-folder
  /// probe, which creates and removes folders.
  void in_turn(const std::function<void()>& f);
  /// Rank 0: from now on the workers are serving, and the destructor (or close()) releases them.
  void open() { open_ = true; }
  /// Rank 0: tells every worker to return from serve(). Idempotent.
  void close();
  /// Workers: computes jobs until rank 0 closes the pool.
  void serve(const Handler& handler);
  /// Rank 0: computes the jobs on the workers, each handed in order to the next free rank (so
  /// the caller puts the longest first), and returns their results in job order. Waits for
  /// messages without spinning (see mpi_pool.cpp).
  std::vector<std::string> run(const std::vector<std::string>& jobs, const OnDone& on_done);
  /// Ends the whole job at once (every rank), with this exit status: MPI_Abort. For the
  /// fault-injection test of the resume; without MPI, std::_Exit.
  [[noreturn]] void abort(int code);

 private:
  int rank_ = 0, size_ = 1;
  bool mpi_ = false, open_ = false;
};

}  // namespace grainfit::calibrate
