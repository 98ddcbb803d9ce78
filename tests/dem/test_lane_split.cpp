// split_evenly: force lanes of about equal cost, each a contiguous run of owners.
#include "dem/lane_split.hpp"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

namespace granary::dem {
namespace {

double cost_between(const std::vector<double>& cost, std::int32_t begin, std::int32_t end) {
    return std::accumulate(cost.begin() + begin, cost.begin() + end, 0.0);
}

// Costs that grow along the owners (as touching pairs do up a silo's bed): equal counts would
// give the last lane most of the work; the split gives each lane its share within one owner.
TEST(LaneSplit, EachLaneCostsItsShareWithinOneOwner) {
    std::vector<double> cost(10'000);
    for (std::size_t i = 0; i < cost.size(); ++i) cost[i] = 1.0 + 0.01 * static_cast<double>(i % 997) + (i > 7000 ? 20.0 : 0.0);
    const double total = cost_between(cost, 0, static_cast<std::int32_t>(cost.size()));
    const double most = *std::max_element(cost.begin(), cost.end());
    for (int lanes : {1, 2, 3, 7}) {
        const std::vector<std::int32_t> begin =
            split_evenly(static_cast<std::int32_t>(cost.size()), lanes, [&](std::int32_t i) { return cost[i]; });
        ASSERT_EQ(begin.size(), static_cast<std::size_t>(lanes) + 1);
        EXPECT_EQ(begin.front(), 0);
        EXPECT_EQ(begin.back(), static_cast<std::int32_t>(cost.size()));
        for (int l = 0; l < lanes; ++l) {
            ASSERT_LE(begin[l], begin[l + 1]);
            EXPECT_NEAR(cost_between(cost, begin[l], begin[l + 1]), total / lanes, most) << lanes << " lanes, lane " << l;
        }
    }
    // The heavy owners (past 7000) are about 90 % of the cost: at 2 lanes, the boundary is among them.
    EXPECT_GT(split_evenly(10'000, 2, [&](std::int32_t i) { return cost[i]; })[1], 7000);
}

// Fewer owners than lanes: some lanes are empty, and every owner is still in exactly one.
TEST(LaneSplit, FewerOwnersThanLanesLeaveSomeLanesEmpty) {
    const std::vector<std::int32_t> begin = split_evenly(2, 4, [](std::int32_t) { return 1.0; });
    EXPECT_EQ(begin, (std::vector<std::int32_t>{0, 1, 1, 2, 2}));
    EXPECT_EQ(split_evenly(0, 2, [](std::int32_t) { return 1.0; }), (std::vector<std::int32_t>{0, 0, 0}));
}

}  // namespace
}  // namespace granary::dem
