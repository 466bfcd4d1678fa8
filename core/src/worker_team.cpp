#include "grainfit/worker_team.hpp"

#include <sched.h>

#include <chrono>

#include "spin_wait.hpp"

namespace grainfit {
namespace {

// How long a worker spins for the next run before it sleeps: longer than the serial part
// between two steps (~7 µs at N = 10,000) and what a loading path does there, short next to a
// step of a run that has stopped stepping. Spinning holds the worker's core only.
constexpr auto kSpinBeforeSleep = std::chrono::microseconds(100);

}  // namespace

WorkerTeam::WorkerTeam(int threads) : size_(threads < 1 ? 1 : threads) {
  // More members than CPUs to run on: some share one, and a spinning member would hold back the
  // one it shares with, so they sleep at once.
  cpu_set_t cpus;
  spin_ = sched_getaffinity(0, sizeof(cpus), &cpus) == 0 && CPU_COUNT(&cpus) >= size_;
  worker_cpu_ = std::make_unique<std::atomic<int>[]>(static_cast<std::size_t>(size_));
  for (int t = 0; t < size_; ++t) worker_cpu_[static_cast<std::size_t>(t)].store(-1, std::memory_order_relaxed);
  threads_.reserve(static_cast<std::size_t>(size_ - 1));
  for (int t = 1; t < size_; ++t) threads_.emplace_back([this, t] { work(t); });
}

WorkerTeam::~WorkerTeam() {
  stop_.store(true, std::memory_order_seq_cst);
  generation_.fetch_add(1, std::memory_order_seq_cst);
  generation_.notify_all();
  for (std::thread& th : threads_) th.join();
}

void WorkerTeam::run_erased(Erased fn, void* body) {
  if (size_ == 1) {
    fn(body, 0, 1);
    return;
  }
  fn_ = fn;
  body_ = body;
  finished_.store(0, std::memory_order_relaxed);
  const int caller_cpu = sched_getcpu();
  caller_cpu_.store(caller_cpu, std::memory_order_relaxed);
  // seq_cst with the workers' sleepers_ increment before they wait: either this load sees a
  // sleeper, or the sleeper's wait sees the new generation and does not block.
  generation_.fetch_add(1, std::memory_order_seq_cst);
  if (sleepers_.load(std::memory_order_seq_cst) > 0) generation_.notify_all();
  // The run's waits, and this one for the workers, spin before they yield where every member
  // has a CPU of its own (spin_wait.hpp): not if a worker was on this CPU in its last run (the
  // scheduler may keep a worker there for a while, and a spin would hold it back).
  bool own_cpu = spin_;
  for (int t = 1; t < size_; ++t)
    if (caller_cpu >= 0 && worker_cpu_[static_cast<std::size_t>(t)].load(std::memory_order_relaxed) == caller_cpu) own_cpu = false;
  OwnCpuScope own(own_cpu);
  fn(body, 0, size_);
  spin_until_at_least(finished_, size_ - 1);
}

void WorkerTeam::work(int t) {
  std::uint32_t seen = 0;
  for (;;) {
    // Spin for the next run; sleep after kSpinBeforeSleep, or at once when this worker shares
    // the caller's CPU (a team on one core: spinning would hold back the caller).
    const auto start = std::chrono::steady_clock::now();
    for (int spins = 0; generation_.load(std::memory_order_acquire) == seen; ++spins) {
      cpu_pause();
      if ((spins & 63) != 63) continue;
      const int cpu = sched_getcpu();
      if (!spin_ || (cpu >= 0 && cpu == caller_cpu_.load(std::memory_order_relaxed)) ||
          std::chrono::steady_clock::now() - start > kSpinBeforeSleep) {
        sleepers_.fetch_add(1, std::memory_order_seq_cst);
        generation_.wait(seen, std::memory_order_seq_cst);  // returns at once if it moved on
        sleepers_.fetch_sub(1, std::memory_order_relaxed);
        break;
      }
    }
    const std::uint32_t now = generation_.load(std::memory_order_acquire);
    if (now == seen) continue;  // woken without a run
    seen = now;
    if (stop_.load(std::memory_order_acquire)) return;
    const int cpu = sched_getcpu();
    worker_cpu_[static_cast<std::size_t>(t)].store(cpu, std::memory_order_relaxed);
    OwnCpuScope own(spin_ && !(cpu >= 0 && cpu == caller_cpu_.load(std::memory_order_relaxed)));
    fn_(body_, t, size_);
    finished_.fetch_add(1, std::memory_order_release);
  }
}

}  // namespace grainfit
