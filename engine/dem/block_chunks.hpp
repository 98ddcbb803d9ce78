#pragma once
// Chunks of the per-particle passes (drift; walls and kick), for the threads of a parallel
// region. Each thread does the chunks of its own block of particles (those whose first particle
// lies in it: System::particle_block, its lane's owners), the same particles in every pass and
// every step, so that their records stay in the cache of the core that wrote them. A chunk can be
// not ready yet (e.g. while a force lane that writes its particles is still running): it is left
// for a later call.
//
// Why no thread takes another's chunks: it was so until session 13 (a faster core took what
// the slower one had not reached), and a chunk then moved between the cores' caches each time
// it changed hands. At 2 threads the wall pass took 3.45 s of thread time against 2.91 s on 1
// thread, and 2.90 s with fixed blocks; the drift 1.87 s against 1.63 s (`perf` case, 0.05 s
// of steady flow, timers in the passes). Alternated 2-thread runs: 1.025x the step rate. The
// pair lanes, most of the step, were fixed per thread already: an unequal pair of cores
// (session 8) slows the step either way.
//
// Every chunk is done exactly once and a particle's arithmetic involves only itself, so the
// results do not depend on which thread did which chunk.
#include <algorithm>
#include <cstdint>
#include <memory>

namespace granary::dem {

class BlockChunks {
public:
    // Serial, before the parallel region: n particles in chunks of `chunk`, none taken.
    void reset(std::int64_t n, std::int64_t chunk) {
        n_ = n;
        chunk_ = std::max<std::int64_t>(1, chunk);
        const std::int64_t count = (n + chunk_ - 1) / chunk_;
        if (count > capacity_) {
            taken_ = std::make_unique<std::uint8_t[]>(count);
            capacity_ = count;
        }
        count_ = count;
        std::fill(taken_.get(), taken_.get() + count_, std::uint8_t{0});
    }

    // Called by the threads of the region: does (work(begin, end)) every chunk that starts in
    // [block_begin, block_end), is ready (ready(begin, end) -> bool) and not done yet. Returns
    // whether some of them are left (not ready).
    template <class Ready, class Work>
    bool take_ready(std::int64_t block_begin, std::int64_t block_end, Ready&& ready, Work&& work) {
        const std::int64_t first = (block_begin + chunk_ - 1) / chunk_;
        const std::int64_t last = std::min(count_, (block_end + chunk_ - 1) / chunk_);
        bool left = false;
        for (std::int64_t c = first; c < last; ++c) {
            if (taken_[c]) continue;
            const std::int64_t begin = c * chunk_, end = std::min(n_, begin + chunk_);
            if (!ready(begin, end)) {
                left = true;
                continue;
            }
            taken_[c] = 1;
            work(begin, end);
        }
        return left;
    }

private:
    std::int64_t n_ = 0, chunk_ = 1, count_ = 0, capacity_ = 0;
    std::unique_ptr<std::uint8_t[]> taken_;  // (each read and written by one thread)
};

}  // namespace granary::dem
