// The trajectory's node storage (trajectory.hpp's allocate_nodes): arrays in
// huge pages where the kernel offers them, and a few freed arrays kept for the
// next of their size; and the threads a build may use.
#include "trackride/trajectory.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <new>
#include <thread>
#include <utility>
#include <vector>

namespace trackride {
namespace {
thread_local bool t_serial_builds = false;
constexpr std::size_t kHugePage = std::size_t{2} << 20;
constexpr std::size_t kSmallestKept = std::size_t{256} << 10, kLargestKept = std::size_t{16} << 20;
constexpr std::size_t kKeptBlocks = 8;

// The size an array of `bytes` is given: whole huge pages from 2 MB, whole
// 64 KB from kSmallestKept (so that arrays of nearly the same size share a
// class), else `bytes`.
std::size_t block_bytes(std::size_t bytes) {
  const std::size_t unit = bytes >= kHugePage ? kHugePage : bytes >= kSmallestKept ? std::size_t{64} << 10 : 1;
  return (bytes + unit - 1) / unit * unit;
}

void* fresh_block(std::size_t bytes) {
  if (bytes < kHugePage) return ::operator new(bytes);
  void* p = std::aligned_alloc(kHugePage, bytes);
  if (!p) throw std::bad_alloc();
  ::madvise(p, bytes, MADV_HUGEPAGE);  // a hint: refused, the pages are 4 KB
  return p;
}

void release_block(void* p, std::size_t bytes) noexcept {
  if (bytes < kHugePage)
    ::operator delete(p);
  else
    std::free(p);
}

// Freed blocks of kSmallestKept..kLargestKept, newest last. Never destroyed,
// so that a trajectory freed during exit still finds it.
struct KeptBlocks {
  std::mutex mutex;
  std::vector<std::pair<void*, std::size_t>> blocks;
  KeptBlocks() { blocks.reserve(kKeptBlocks); }  // so that keeping one never allocates
};
KeptBlocks& kept_blocks() {
  static KeptBlocks* const kept = new KeptBlocks;
  return *kept;
}
}  // namespace

void* allocate_nodes(std::size_t bytes) {
  const std::size_t size = block_bytes(bytes);
  if (size >= kSmallestKept && size <= kLargestKept) {
    KeptBlocks& kept = kept_blocks();
    const std::lock_guard<std::mutex> lock(kept.mutex);
    for (auto b = kept.blocks.rbegin(); b != kept.blocks.rend(); ++b)
      if (b->second == size) {
        void* p = b->first;
        kept.blocks.erase(std::next(b).base());
        return p;
      }
  }
  return fresh_block(size);
}

void free_nodes(void* p, std::size_t bytes) noexcept {
  const std::size_t size = block_bytes(bytes);
  if (p && size >= kSmallestKept && size <= kLargestKept) {
    KeptBlocks& kept = kept_blocks();
    std::pair<void*, std::size_t> evicted{nullptr, 0};
    {
      const std::lock_guard<std::mutex> lock(kept.mutex);
      if (kept.blocks.size() == kKeptBlocks) {
        evicted = kept.blocks.front();
        kept.blocks.erase(kept.blocks.begin());
      }
      kept.blocks.emplace_back(p, size);
    }
    if (evicted.first) release_block(evicted.first, evicted.second);
    return;
  }
  release_block(p, size);
}

SerialTrajectoryBuilds::SerialTrajectoryBuilds() : previous_(t_serial_builds) { t_serial_builds = true; }
SerialTrajectoryBuilds::~SerialTrajectoryBuilds() { t_serial_builds = previous_; }

unsigned trajectory_build_threads() {
  return t_serial_builds ? 1u : std::max(1u, std::thread::hardware_concurrency());
}


}  // namespace trackride
