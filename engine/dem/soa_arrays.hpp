#pragma once
// Operations on one array of a structure of arrays (ParticleStore, RigidClumps), applied to
// each array in turn so that they stay aligned.
#include <cstdint>
#include <new>
#include <type_traits>
#include <vector>

namespace granary::dem {

// Reorders a: new index k holds the element that was at order[k]. The reordered copy is made
// in `scratch` (room for order.size() elements, their storage only) and copied back: `a` keeps
// its buffer. (A fresh copy swapped in at every rebuild, the old one freed, leaves a hole of the
// array's size in the heap, resident while the run steps; a mapped scratch is given back.)
template <class T>
void apply_order(std::vector<T>& a, const std::vector<std::int32_t>& order, void* scratch) {
    static_assert(std::is_trivially_destructible_v<T>);
    T* const out = static_cast<T*>(scratch);
    const std::int64_t n = static_cast<std::int64_t>(order.size());
#pragma omp parallel if (n >= 16384)  // (a rebuild's serial part otherwise)
    {
#pragma omp for schedule(static)
        for (std::int64_t k = 0; k < n; ++k) new (out + k) T(a[order[k]]);
#pragma omp for schedule(static)
        for (std::int64_t k = 0; k < n; ++k) a[k] = out[k];
    }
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
