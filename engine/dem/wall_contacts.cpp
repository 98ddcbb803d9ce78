#include "dem/wall_contacts.hpp"

#include <algorithm>

namespace granary::dem {

void WallContactList::build(const ParticleStore& p, const std::vector<std::unique_ptr<Wall>>& walls,
                            std::span<const double> half_skin) {
    // Live histories by particle id.
    struct Old {
        std::int64_t id;
        WallSlot slot;
    };
    std::vector<Old> old;
    for (std::size_t i = 0; i + 1 < first.size(); ++i)
        for (std::int32_t k = first[i]; k < first[i + 1]; ++k)
            if (slots[k].wall >= 0) old.push_back({ids_at_build[i], slots[k]});
    std::sort(old.begin(), old.end(), [](const Old& a, const Old& b) { return a.id < b.id; });

    const std::size_t n = p.size();
    // Candidates: fixed blocks of particles, each scanned into its own buffers by whichever
    // thread takes it (dynamic: the wall particles are bunched, e.g. in the hopper, at the
    // start of the particle order); concatenated in block order they are the CSR.
    first.assign(n + 1, 0);
    constexpr std::size_t kBlock = 1024;
    const std::size_t blocks = (n + kBlock - 1) / kBlock;
    std::vector<std::vector<std::int32_t>> block_walls(blocks), block_prims(blocks);
#pragma omp parallel
    {
        std::vector<int> found;
#pragma omp for schedule(dynamic, 1)
        for (std::size_t b = 0; b < blocks; ++b) {
            // Private while they grow, moved in when done: the vectors of neighbouring blocks
            // share cache lines, and each push_back writes an end pointer.
            std::vector<std::int32_t> bw, bp;
            for (std::size_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
                const std::size_t before = bw.size();
                for (std::size_t w = 0; w < walls.size(); ++w) {
                    if (!walls[w]->active()) continue;
                    found.clear();
                    walls[w]->candidates(p.position[i], p.radius[i] + 2.0 * half_skin[i], found);
                    for (int prim : found) {
                        bw.push_back(static_cast<std::int32_t>(w));
                        bp.push_back(prim);
                    }
                }
                first[i + 1] = static_cast<std::int32_t>(bw.size() - before);
            }
            block_walls[b] = std::move(bw);
            block_prims[b] = std::move(bp);
        }
    }
    for (std::size_t i = 0; i < n; ++i) first[i + 1] += first[i];
    candidate_wall.clear();
    candidate_primitive.clear();
    for (std::size_t b = 0; b < blocks; ++b) {
        candidate_wall.insert(candidate_wall.end(), block_walls[b].begin(), block_walls[b].end());
        candidate_primitive.insert(candidate_primitive.end(), block_prims[b].begin(), block_prims[b].end());
    }
    slots.assign(first.back(), WallSlot{});
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
        if (first[i] == first[i + 1]) continue;  // (most particles: no search of `old` then)
        // Slots: one per candidate, the live histories of this particle first.
        auto it = std::lower_bound(old.begin(), old.end(), p.id[i],
                                   [](const Old& o, std::int64_t id) { return o.id < id; });
        std::int32_t k = first[i];
        const auto walls_begin = candidate_wall.begin() + first[i], walls_end = candidate_wall.begin() + first[i + 1];
        for (; it != old.end() && it->id == p.id[i] && k < first[i + 1]; ++it) {
            const std::int32_t w = it->slot.wall;
            const bool still_near = std::find(walls_begin, walls_end, w) != walls_end;
            if (still_near) slots[k++] = it->slot;
        }
    }
    ids_at_build = p.id;
}

}  // namespace granary::dem
