#pragma once
// Work sharing for the per-particle passes (drift, walls and kick): the particles are cut into
// fixed chunks, and the threads of a parallel region claim them at run time. Each thread starts
// at a particle of its choice (its own lane's, for cache locality) and goes on upwards, wrapping
// around, taking every chunk not yet taken, so a slower core ends up with fewer chunks. (The
// two vCPUs of the benchmark machine differ by ~30 % in memory bandwidth, measured with a
// triad on 24 MB pinned to each: a fixed split left the faster one waiting at every barrier.)
// A chunk may also have to wait until it is ready (e.g. until the force lanes that write its
// particles are done): a thread then takes ready chunks elsewhere, or yields.
//
// Every chunk is done exactly once and a particle's arithmetic involves only itself, so the
// results do not depend on which thread did which chunk.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>

namespace granary::dem {

class ChunkClaims {
public:
    // Serial, before the parallel region: n particles in chunks of `chunk`, none taken.
    void reset(std::int64_t n, std::int64_t chunk) {
        n_ = n;
        chunk_ = std::max<std::int64_t>(1, chunk);
        const std::int64_t count = (n + chunk_ - 1) / chunk_;
        if (count > capacity_) {
            taken_ = std::make_unique<std::atomic<std::uint8_t>[]>(count);
            capacity_ = count;
        }
        count_ = count;
        for (std::int64_t c = 0; c < count_; ++c) taken_[c].store(0, std::memory_order_relaxed);
        left_.store(count_, std::memory_order_relaxed);
    }

    // Called by every thread of the region. ready(begin, end) -> bool; work(begin, end).
    // Returns when every chunk has been done (by some thread).
    template <class Ready, class Work>
    void run(std::int64_t start_particle, Ready&& ready, Work&& work) {
        if (count_ == 0) return;
        const std::int64_t first = std::clamp<std::int64_t>(start_particle / chunk_, 0, count_ - 1);
        while (left_.load(std::memory_order_acquire) > 0) {
            bool progressed = false;
            for (std::int64_t s = 0; s < count_; ++s) {
                const std::int64_t c = (first + s) % count_;
                if (taken_[c].load(std::memory_order_relaxed)) continue;
                const std::int64_t begin = c * chunk_, end = std::min(n_, begin + chunk_);
                if (!ready(begin, end)) continue;
                if (taken_[c].exchange(1, std::memory_order_acq_rel)) continue;
                work(begin, end);
                left_.fetch_sub(1, std::memory_order_acq_rel);
                progressed = true;
            }
            if (!progressed) std::this_thread::yield();
        }
    }

private:
    std::int64_t n_ = 0, chunk_ = 1, count_ = 0, capacity_ = 0;
    std::unique_ptr<std::atomic<std::uint8_t>[]> taken_;
    std::atomic<std::int64_t> left_{0};
};

}  // namespace granary::dem
