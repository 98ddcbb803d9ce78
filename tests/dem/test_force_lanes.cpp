// Force lanes: each lane's reach (the particles whose sums it zeroes, writes, and that the wall
// pass waits for it on) is exactly its owners and their partners.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>

#include "contact_test_support.hpp"
#include "dem/system.hpp"

namespace granary::dem {
namespace {

TEST(ForceLanes, EachLaneReachesExactlyItsOwnersAndTheirPartners) {
    const test::BoxSpec box{.count = 3000, .side = 0.06};
    SystemSettings s = test::box_settings();
    s.force_lanes = 3;
    System sys(s);
    test::add_box_materials_and_walls(sys, box);
    test::add_box_particles(sys, box);
    sys.run(600);  // settling: grains in contact, lists rebuilt
    ASSERT_GT(sys.rebuild_count(), 1);
    const NeighborList& nl = sys.neighbors();
    std::int32_t next_owner = 0;
    for (int lane = 0; lane < s.force_lanes; ++lane) {
        const System::LaneExtent e = sys.lane_extent(lane);
        EXPECT_EQ(e.owners_begin, next_owner) << "lane " << lane;
        ASSERT_LT(e.owners_begin, e.owners_end) << "lane " << lane;
        next_owner = e.owners_end;
        std::int32_t lo = e.owners_begin, hi = e.owners_end;
        for (std::int32_t i = e.owners_begin; i < e.owners_end; ++i)
            for (std::int32_t k = nl.first[i]; k < nl.first[i + 1]; ++k) {
                lo = std::min(lo, nl.partner[k]);
                hi = std::max(hi, nl.partner[k] + 1);
            }
        EXPECT_EQ(e.reach_begin, lo) << "lane " << lane;
        EXPECT_EQ(e.reach_end, hi) << "lane " << lane;
    }
    EXPECT_EQ(next_owner, static_cast<std::int32_t>(sys.particles.size()));
    // In a bed sorted by cell, the lowest lane's partners are near it: its reach ends well
    // before the top of the bed.
    EXPECT_LT(sys.lane_extent(0).reach_end, sys.lane_extent(2).owners_begin);
}

}  // namespace
}  // namespace granary::dem
