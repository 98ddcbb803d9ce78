#pragma once
// Work sharing for the per-particle passes (drift, walls and kick): the particles are cut into
// fixed chunks, and the threads of a parallel region claim them at run time. Each thread starts
// at a particle of its choice (its own lane's, for cache locality) and goes on upwards, wrapping
// around, taking every chunk not yet taken, so a slower core ends up with fewer chunks. (The
// two vCPUs of the benchmark machine differ by ~30 % in memory bandwidth, measured with a
// triad on 24 MB pinned to each: a fixed split left the faster one waiting at every barrier.)
// A chunk can also be not ready yet (e.g. while a force lane that writes its particles is still
// running): it is left for a later call. Nothing waits here: a thread that finds nothing ready
// returns, and waits (asleep, with OMP_WAIT_POLICY=PASSIVE) at the region's next barrier, not
// spinning on a core that the other thread may share.
//
// Every chunk is done exactly once and a particle's arithmetic involves only itself, so the
// results do not depend on which thread did which chunk.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>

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
    }

    // Called by the threads of the region: takes and does (work(begin, end)) every chunk that is
    // ready (ready(begin, end) -> bool) and not taken, until none is left that is both. The
    // chunks being done by other threads may still be in progress on return.
    template <class Ready, class Work>
    void take_ready(std::int64_t start_particle, Ready&& ready, Work&& work) {
        if (count_ == 0) return;
        const std::int64_t first = std::clamp<std::int64_t>(start_particle / chunk_, 0, count_ - 1);
        for (bool progressed = true; progressed;) {
            progressed = false;
            for (std::int64_t s = 0; s < count_; ++s) {
                const std::int64_t c = (first + s) % count_;
                if (taken_[c].load(std::memory_order_relaxed)) continue;
                const std::int64_t begin = c * chunk_, end = std::min(n_, begin + chunk_);
                if (!ready(begin, end)) continue;
                if (taken_[c].exchange(1, std::memory_order_acq_rel)) continue;
                work(begin, end);
                progressed = true;
            }
        }
    }

private:
    std::int64_t n_ = 0, chunk_ = 1, count_ = 0, capacity_ = 0;
    std::unique_ptr<std::atomic<std::uint8_t>[]> taken_;
};

}  // namespace granary::dem
