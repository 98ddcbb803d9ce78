#pragma once
// Operations on one array of a structure of arrays (ParticleStore, RigidClumps), applied to
// each array in turn so that they stay aligned.
#include <cstdint>
#include <vector>

namespace granary::dem {

// Reorders a: new index k holds the element that was at order[k].
template <class T>
void apply_order(std::vector<T>& a, const std::vector<std::int32_t>& order) {
    std::vector<T> out(order.size());
    const std::int64_t n = static_cast<std::int64_t>(order.size());
#pragma omp parallel for schedule(static) if (n >= 16384)  // (a rebuild's serial part otherwise)
    for (std::int64_t k = 0; k < n; ++k) out[k] = a[order[k]];
    a.swap(out);
}

// Removes the elements whose flag is set, keeping the others in order.
template <class T>
void drop_flagged(std::vector<T>& a, const std::vector<char>& flag) {
    std::size_t w = 0;
    for (std::size_t r = 0; r < a.size(); ++r)
        if (!flag[r]) a[w++] = a[r];
    a.resize(w);
}

}  // namespace granary::dem
