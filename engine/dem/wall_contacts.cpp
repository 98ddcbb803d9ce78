#include "dem/wall_contacts.hpp"

#include <algorithm>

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
    std::vector<std::vector<std::int32_t>> walls_of(n), prims_of(n);
#pragma omp parallel for schedule(dynamic, 512)
    for (std::size_t i = 0; i < n; ++i) {
        std::vector<int> found;
        for (std::size_t w = 0; w < walls.size(); ++w) {
            if (!walls[w]->active()) continue;
            found.clear();
            walls[w]->candidates(p.position[i], p.radius[i] + skin, found);
            for (int prim : found) {
                walls_of[i].push_back(static_cast<std::int32_t>(w));
                prims_of[i].push_back(prim);
            }
        }
    }
    first.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) first[i + 1] = first[i] + static_cast<std::int32_t>(walls_of[i].size());
    candidate_wall.resize(first.back());
    candidate_primitive.resize(first.back());
    slots.assign(first.back(), WallSlot{});
    for (std::size_t i = 0; i < n; ++i) {
        std::copy(walls_of[i].begin(), walls_of[i].end(), candidate_wall.begin() + first[i]);
        std::copy(prims_of[i].begin(), prims_of[i].end(), candidate_primitive.begin() + first[i]);
        // Slots: one per candidate, the live histories of this particle first.
        auto it = std::lower_bound(old.begin(), old.end(), p.id[i],
                                   [](const Old& o, std::int64_t id) { return o.id < id; });
        std::int32_t k = first[i];
        for (; it != old.end() && it->id == p.id[i] && k < first[i + 1]; ++it) {
            const std::int32_t w = it->slot.wall;
            const bool still_near = std::find(walls_of[i].begin(), walls_of[i].end(), w) != walls_of[i].end();
            if (still_near) slots[k++] = it->slot;
        }
    }
    ids_at_build = p.id;
}

}  // namespace granary::dem
