#pragma once
// Chunks of the per-particle passes (drift; walls and kick), for the threads of a parallel
// region. Each thread does the chunks of its own block of particles (those whose first particle
// lies in it: System::particle_block, its lane's owners), the same particles in every pass and
// every step, so that their records stay in the cache of the core that wrote them. Cut at the
// blocks' boundaries, the chunks give each thread exactly its block: on a fixed grid the chunk
// across a boundary would give one thread up to a chunk of the next one's (1024 particles, 7 % of
// a 2-thread block), whatever the lanes' balance. A chunk can be not ready yet (e.g. while a force lane that writes its
// particles is still running): it is left for a later call.
//
// Why no thread takes another's chunks: a chunk that changes hands moves between the cores'
// caches, which costs more thread time in the wall pass and the drift than a faster core gains
// by taking a slower one's work (the pair lanes, most of the step, are fixed per thread anyway).
//
// Every chunk is done exactly once and a particle's arithmetic involves only itself, so the
// results do not depend on which thread did which chunk.
#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

namespace granary::dem {

class BlockChunks {
public:
    // Serial, before the parallel region: n particles in chunks of at most `chunk`, none taken,
    // cut also at `cuts` (the threads' block boundaries, ascending: a chunk then never spans two
    // blocks, and each thread does exactly its block).
    void reset(std::int64_t n, std::int64_t chunk, std::span<const std::int64_t> cuts = {}) {
        chunk = std::max<std::int64_t>(1, chunk);
        begin_.clear();
        std::int64_t segment_begin = 0;
        for (std::size_t c = 0; c <= cuts.size(); ++c) {
            const std::int64_t segment_end = c < cuts.size() ? std::clamp(cuts[c], segment_begin, n) : n;
            for (std::int64_t b = segment_begin; b < segment_end; b += chunk) begin_.push_back(b);
            segment_begin = segment_end;
        }
        begin_.push_back(n);
        taken_.assign(begin_.size() - 1, 0);
    }

    // Called by the threads of the region: does (work(begin, end)) every chunk that starts in
    // [block_begin, block_end), is ready (ready(begin, end) -> bool) and not done yet. Returns
    // whether some of them are left (not ready).
    template <class Ready, class Work>
    bool take_ready(std::int64_t block_begin, std::int64_t block_end, Ready&& ready, Work&& work) {
        const auto chunk_starts_end = begin_.end() - 1;
        const auto first = std::lower_bound(begin_.begin(), chunk_starts_end, block_begin) - begin_.begin();
        const auto last = std::lower_bound(begin_.begin(), chunk_starts_end, block_end) - begin_.begin();
        bool left = false;
        for (auto c = first; c < last; ++c) {
            if (taken_[c]) continue;
            const std::int64_t begin = begin_[c], end = begin_[c + 1];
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
    std::vector<std::int64_t> begin_;   // chunk c is [begin_[c], begin_[c + 1])
    std::vector<std::uint8_t> taken_;   // (each read and written by one thread)
};

}  // namespace granary::dem
