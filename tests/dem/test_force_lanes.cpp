// Force lanes: each lane's reach (the particles whose sums it zeroes, writes, and that the wall
// pass waits for it on) is exactly its owners and their partners; the pair kernel of every
// width gives a lane's sums the same bits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <vector>

#include "contact_test_support.hpp"
#include "dem/kernel_lanes.hpp"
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

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(T) * a.size()) == 0;
}

// A pour of 400 grains in a box, 3000 steps, its pair kernel capped at `kernel_width` lanes.
std::unique_ptr<System> pour(int kernel_width, int threads, int force_lanes) {
    struct Uncap {
        ~Uncap() { limit_kernel_lanes(0); }
    } uncap;
    limit_kernel_lanes(kernel_width);
    const test::BoxSpec box{.count = 400, .side = 0.04};
    SystemSettings s = test::box_settings();
    s.threads = threads;
    s.force_lanes = force_lanes;
    s.adapt_threads = false;
    auto sys = test::make_box(s, box);
    sys->run(3000);
    return sys;
}

// The kernel of `width` lanes gives the bits of the one-contact kernel, a lane per thread and
// a lane cut into sub-segments (two threads, one lane: their logged sums).
void expect_width_gives_one_contact_bits(int width) {
    for (const auto& [threads, force_lanes] : {std::pair{1, 2}, std::pair{2, 1}}) {
        const auto one = pour(1, threads, force_lanes);
        const auto wide = pour(width, threads, force_lanes);
        EXPECT_GT(one->contact_count(), 100);
        EXPECT_EQ(one->rebuild_count(), wide->rebuild_count());
        EXPECT_TRUE(same_bytes(one->particles.position, wide->particles.position)) << threads << " threads";
        EXPECT_TRUE(same_bytes(one->particles.velocity, wide->particles.velocity)) << threads << " threads";
        EXPECT_TRUE(same_bytes(one->particles.angular_velocity, wide->particles.angular_velocity)) << threads << " threads";
        EXPECT_TRUE(same_bytes(one->particles.force, wide->particles.force)) << threads << " threads";
        EXPECT_TRUE(same_bytes(one->neighbors().history, wide->neighbors().history)) << threads << " threads";
    }
}

TEST(KernelWidths, TheFourLaneKernelGivesAPourTheBitsOfTheOneContactKernel) {
    if (supported_kernel_lanes() < 4) GTEST_SKIP() << "this CPU has no AVX2: the four-lane kernel is not run here";
    expect_width_gives_one_contact_bits(4);
}

TEST(KernelWidths, TheEightLaneKernelGivesAPourTheBitsOfTheOneContactKernel) {
    if (supported_kernel_lanes() < 8) GTEST_SKIP() << "this CPU has no AVX-512: the eight-lane kernel is not run here";
    expect_width_gives_one_contact_bits(8);
}

}  // namespace
}  // namespace granary::dem
