#pragma once
// Owners 0 .. n-1, in order, split into `lanes` contiguous runs of about equal cost: lane l
// (l >= 1) begins at the first owner whose predecessors cost at least total * l / lanes, so no
// lane exceeds its share by more than one owner's cost. Returns lanes + 1 boundaries (the
// last is n).
#include <cstdint>
#include <vector>

namespace granary::dem {

// (Each owner is costed twice, in the sum and in the walk, rather than kept in an array of n:
// the costs are cheap, and the rebuild's transient arrays set the peak memory.)
template <class Cost>
std::vector<std::int32_t> split_evenly(std::int32_t n, int lanes, Cost&& cost_of_owner) {
    double total = 0.0;
    for (std::int32_t i = 0; i < n; ++i) total += cost_of_owner(i);
    std::vector<std::int32_t> begin(lanes + 1, n);
    begin[0] = 0;
    double before = 0.0;  // the cost of owners 0 .. i-1
    int lane = 1;
    for (std::int32_t i = 0; i < n && lane < lanes; before += cost_of_owner(i), ++i)
        while (lane < lanes && before >= total * lane / lanes) begin[lane++] = i;
    return begin;
}

}  // namespace granary::dem
