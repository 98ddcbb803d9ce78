#include "dem/wall_contacts.hpp"

#include <algorithm>

#include <omp.h>

namespace granary::dem {

void WallContactList::build(const ParticleStore& p, const std::vector<std::unique_ptr<Wall>>& walls,
                            double skin) {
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
    // Candidates: each thread scans a contiguous block of particles into its own flat buffers;
    // concatenated in thread order they are the CSR in particle order.
    first.assign(n + 1, 0);
    std::vector<std::vector<std::int32_t>> block_walls, block_prims;
#pragma omp parallel
    {
#pragma omp single
        {
            block_walls.resize(omp_get_num_threads());
            block_prims.resize(omp_get_num_threads());
        }
        std::vector<std::int32_t>& bw = block_walls[omp_get_thread_num()];
        std::vector<std::int32_t>& bp = block_prims[omp_get_thread_num()];
        std::vector<int> found;
#pragma omp for schedule(static)
        for (std::size_t i = 0; i < n; ++i) {
            const std::size_t before = bw.size();
            for (std::size_t w = 0; w < walls.size(); ++w) {
                if (!walls[w]->active()) continue;
                found.clear();
                walls[w]->candidates(p.position[i], p.radius[i] + skin, found);
                for (int prim : found) {
                    bw.push_back(static_cast<std::int32_t>(w));
                    bp.push_back(prim);
                }
            }
            first[i + 1] = static_cast<std::int32_t>(bw.size() - before);
        }
    }
    for (std::size_t i = 0; i < n; ++i) first[i + 1] += first[i];
    candidate_wall.clear();
    candidate_primitive.clear();
    for (std::size_t t = 0; t < block_walls.size(); ++t) {
        candidate_wall.insert(candidate_wall.end(), block_walls[t].begin(), block_walls[t].end());
        candidate_primitive.insert(candidate_primitive.end(), block_prims[t].begin(), block_prims[t].end());
    }
    slots.assign(first.back(), WallSlot{});
    for (std::size_t i = 0; i < n; ++i) {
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
