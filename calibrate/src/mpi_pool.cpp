#include "grainfit/calibrate/mpi_pool.hpp"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <thread>

#ifdef GRAINFIT_HAS_MPI
// Only the C API: the deprecated C++ bindings' header does not compile cleanly with -Wextra.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace grainfit::calibrate {

bool MpiPool::built_with_mpi() {
#ifdef GRAINFIT_HAS_MPI
  return true;
#else
  return false;
#endif
}

bool MpiPool::launched_by_mpi() {
  // Open MPI's mpirun sets OMPI_COMM_WORLD_SIZE; MPICH's and Slurm's srun (--mpi=pmi2 or pmix)
  // set PMI_SIZE / PMIX_RANK. Not SLURM_PROCID: a batch script's own shell has it too.
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

#ifndef GRAINFIT_HAS_MPI

MpiPool::MpiPool(int*, char***) {}
MpiPool::~MpiPool() = default;
void MpiPool::close() {}
bool MpiPool::agree(bool ok) { return ok; }
void MpiPool::in_turn(const std::function<void()>&) {}
void MpiPool::serve(const Handler&) {}
std::vector<std::string> MpiPool::run(const std::vector<std::string>& jobs, const OnDone&) {
  return std::vector<std::string>(jobs.size());  // never called: distributed() is false
}
void MpiPool::abort(int code) { std::_Exit(code); }

#else

namespace {

constexpr int kJobTag = 1, kResultTag = 2, kStopTag = 3;

// Open MPI's blocking calls (MPI_Recv, MPI_Wait, MPI_Probe) spin in its progress loop at 100 %
// of a core, even on the shared-memory transport. Rank 0 and idle workers wait most of the time,
// and on a 2-core machine a spinning rank 0 would take a core from the two workers. So every wait
// probes and sleeps, 50 µs at first, doubling up to 5 ms: against evaluations of seconds to
// minutes that latency costs nothing, and an idle rank uses well under 1 % of a core.
MPI_Status wait_for_message(int source) {
  auto pause = std::chrono::microseconds(50);
  while (true) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (flag) return st;
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, std::chrono::microseconds(5000));
  }
}

/// A message is the job's index (8 bytes) followed by its text.
void send_indexed(int to, int tag, std::uint64_t index, const std::string& text) {
  std::string buf(sizeof index, '\0');
  std::memcpy(buf.data(), &index, sizeof index);
  buf += text;
  MPI_Send(buf.data(), static_cast<int>(buf.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD);
}

/// Receives the message `st` announced; returns (index, text).
std::pair<std::uint64_t, std::string> receive_indexed(const MPI_Status& probed) {
  int count = 0;
  MPI_Get_count(&probed, MPI_BYTE, &count);
  std::string buf(static_cast<std::size_t>(count), '\0');
  MPI_Recv(buf.data(), count, MPI_BYTE, probed.MPI_SOURCE, probed.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  std::uint64_t index = 0;
  if (buf.size() >= sizeof index) std::memcpy(&index, buf.data(), sizeof index);
  return {index, buf.size() >= sizeof index ? buf.substr(sizeof index) : std::string()};
}

}  // namespace

MpiPool::MpiPool(int* argc, char*** argv) {
  if (!launched_by_mpi()) return;
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) {
    int provided = 0;
    // Only the main thread talks to MPI (rank 0's evaluator calls run() from it).
    MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  }
  mpi_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiPool::~MpiPool() {
  if (!mpi_) return;
  close();
  MPI_Finalize();
}

bool MpiPool::agree(bool ok) {
  if (!mpi_) return ok;
  int v = ok ? 1 : 0;
  MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return v != 0;
}

void MpiPool::in_turn(const std::function<void()>& f) {
  if (!mpi_) return;
  for (int r = 1; r < size_; ++r) {
    if (rank_ == r) f();
    MPI_Barrier(MPI_COMM_WORLD);
  }
}

void MpiPool::close() {
  if (!mpi_ || rank_ != 0 || !open_) return;
  open_ = false;
  for (int r = 1; r < size_; ++r) MPI_Send(nullptr, 0, MPI_BYTE, r, kStopTag, MPI_COMM_WORLD);
}

void MpiPool::serve(const Handler& handler) {
  if (!mpi_ || rank_ == 0) return;
  while (true) {
    const MPI_Status st = wait_for_message(0);
    if (st.MPI_TAG == kStopTag) {
      MPI_Recv(nullptr, 0, MPI_BYTE, 0, kStopTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      return;
    }
    auto [index, job] = receive_indexed(st);
    send_indexed(0, kResultTag, index, handler(job));
  }
}

std::vector<std::string> MpiPool::run(const std::vector<std::string>& jobs, const OnDone& on_done) {
  std::vector<std::string> results(jobs.size());
  if (!mpi_ || rank_ != 0) return results;
  std::size_t next = 0, outstanding = 0;
  // Each worker holds at most one job, so a free rank always takes the next one in the order
  // given, and a slow rank never sits on a queue that others could run.
  for (int r = 1; r < size_ && next < jobs.size(); ++r, ++next, ++outstanding)
    send_indexed(r, kJobTag, next, jobs[next]);
  while (outstanding > 0) {
    const MPI_Status st = wait_for_message(MPI_ANY_SOURCE);
    auto [index, text] = receive_indexed(st);
    --outstanding;
    if (next < jobs.size()) {
      send_indexed(st.MPI_SOURCE, kJobTag, next, jobs[next]);
      ++next;
      ++outstanding;
    }
    if (index < results.size()) {
      results[index] = std::move(text);
      if (on_done) on_done(index, results[index]);
    }
  }
  return results;
}

void MpiPool::abort(int code) {
  if (mpi_) MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

#endif

}  // namespace grainfit::calibrate
