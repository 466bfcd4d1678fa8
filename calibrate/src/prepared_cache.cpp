#include "grainfit/calibrate/prepared_cache.hpp"

#include <algorithm>

namespace grainfit::calibrate {

std::shared_ptr<const PreparedSample> PreparedCache::find(const std::string& key) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = std::find_if(entries_.begin(), entries_.end(), [&](const auto& e) { return e.first == key; });
  return it == entries_.end() ? nullptr : it->second;
}

void PreparedCache::insert(const std::string& key, std::shared_ptr<const PreparedSample> sample) {
  if (!sample) return;
  const std::size_t bytes = estimated_bytes(sample->sim);
  std::lock_guard<std::mutex> lock(mutex_);
  if (bytes > max_bytes_) return;
  if (std::any_of(entries_.begin(), entries_.end(), [&](const auto& e) { return e.first == key; })) return;
  while (!entries_.empty() && bytes_ + bytes > max_bytes_) {
    bytes_ -= estimated_bytes(entries_.front().second->sim);
    entries_.pop_front();
  }
  entries_.emplace_back(key, std::move(sample));
  bytes_ += bytes;
}

std::size_t PreparedCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

std::size_t PreparedCache::estimated_bytes(const Simulation& sim) {
  return 230 * sim.particles().size() + 160 * sim.pairs().size();
}

}  // namespace grainfit::calibrate
