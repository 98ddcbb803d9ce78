// The checkpoint's byte format is fixed: a checkpoint of a fixed state has known bytes (their
// digest), so a change of layout or order is caught here, not by a resume that misreads.
#include <gtest/gtest.h>

#include <cstdint>
#include <sstream>
#include <string>

#include "contact_test_support.hpp"
#include "dem/system.hpp"

namespace granary::dem {
namespace {

std::uint64_t fnv1a(const std::string& bytes) {
    std::uint64_t h = 14695981039346656037ULL;
    for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ULL;
    return h;
}

// A box of spheres and two dimers, with speed skins, poured for 2000 steps: every section of the
// checkpoint holds data (particles, clumps, pair and wall histories, half-skins, lanes).
SystemSettings golden_settings() {
    SystemSettings s = test::box_settings();
    s.threads = 1;
    s.skin_speed_time_s = 100 * s.time_step_s;
    s.skin_max_factor = 4.0;
    return s;
}

void set_up_golden_box(System& sys, const test::BoxSpec& box) {
    test::add_box_materials_and_walls(sys, box);
    sys.add_clump_shape(ClumpShape::row(2, 1.6));
}

std::string golden_checkpoint(const test::BoxSpec& box) {
    System sys(golden_settings());
    set_up_golden_box(sys, box);
    test::add_box_particles(sys, box);
    sys.add_clump(0, 4e-3, Vec3(0.02, 0.02, 0.045), Vec3::Zero(), Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3::UnitY())), 0);
    sys.add_clump(0, 4e-3, Vec3(0.03, 0.025, 0.05), Vec3(0, 0, -0.1), Eigen::Quaterniond::Identity(), 0);
    sys.run(2000);
    std::stringstream out;
    sys.save(out);
    return out.str();
}

TEST(CheckpointFormat, TheBytesOfAFixedStateAreThoseOfTheFormat) {
    const test::BoxSpec box{.count = 300, .side = 0.04};
    const std::string bytes = golden_checkpoint(box);
    std::printf("[checkpoint] %zu bytes, digest %016llx\n", bytes.size(), static_cast<unsigned long long>(fnv1a(bytes)));
    EXPECT_EQ(bytes.size(), std::size_t{88671});
    EXPECT_EQ(fnv1a(bytes), std::uint64_t{0xae5f8f16404b2e78});

    // Loaded into a fresh system and saved again: the same bytes.
    System loaded(golden_settings());
    set_up_golden_box(loaded, box);
    std::stringstream in(bytes);
    loaded.load(in);
    std::stringstream again;
    loaded.save(again);
    EXPECT_TRUE(again.str() == bytes);
}

}  // namespace
}  // namespace granary::dem
