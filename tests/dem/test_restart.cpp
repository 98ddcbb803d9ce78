// Checkpoint/restart: a run interrupted by save() and continued in a freshly built System
// after load() ends bit-identical to the uninterrupted run.
#include <gtest/gtest.h>

#include <cstring>
#include <sstream>
#include <string>

#include "contact_test_support.hpp"
#include "dem/system.hpp"

namespace granary::dem {
namespace {

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(T) * a.size()) == 0;
}

int wall_touching(const System& sys, double side) {
    int n = 0;
    const ParticleStore& p = sys.particles;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const Vec3& x = p.position[i];
        const double r = p.radius[i];
        n += x.z() < r || x.x() < r || x.y() < r || x.x() > side - r || x.y() > side - r;
    }
    return n;
}

void expect_restart_continues_bit_identically(const SystemSettings& s) {
    const test::BoxSpec box{.count = 400, .side = 0.04};
    const long long half = 3000, total = 6000;  // 0.06 s and 0.12 s into the pour

    System reference(s);
    test::add_box_materials_and_walls(reference, box);
    test::add_box_particles(reference, box);
    reference.run(half);
    std::stringstream checkpoint;
    reference.save(checkpoint);
    const int pair_contacts = reference.contact_count();
    const int wall_contacts = wall_touching(reference, box.side);
    const long long builds_at_save = reference.rebuild_count();
    reference.run(total - half);

    // A fresh System: same settings, materials and walls set up again, then load().
    System restarted(s);
    test::add_box_materials_and_walls(restarted, box);
    restarted.load(checkpoint);
    EXPECT_EQ(restarted.step_count(), half);
    EXPECT_EQ(restarted.rebuild_count(), builds_at_save);
    restarted.run(total - half);

    std::printf("[restart] saved at step %lld with %d pair contacts and %d wall contacts; %lld rebuilds"
                " after the restart; %d pair contacts at the end\n",
                half, pair_contacts, wall_contacts, restarted.rebuild_count() - builds_at_save,
                restarted.contact_count());
    EXPECT_GT(pair_contacts, 20);
    EXPECT_GT(wall_contacts, 20);
    EXPECT_GT(restarted.rebuild_count(), builds_at_save + 5);

    EXPECT_EQ(restarted.step_count(), reference.step_count());
    EXPECT_EQ(restarted.time(), reference.time());
    EXPECT_EQ(restarted.rebuild_count(), reference.rebuild_count());
    ASSERT_EQ(restarted.particles.size(), reference.particles.size());
    EXPECT_TRUE(same_bytes(restarted.particles.id, reference.particles.id));
    EXPECT_TRUE(same_bytes(restarted.particles.position, reference.particles.position));
    EXPECT_TRUE(same_bytes(restarted.particles.velocity, reference.particles.velocity));
    EXPECT_TRUE(same_bytes(restarted.particles.angular_velocity, reference.particles.angular_velocity));
    EXPECT_TRUE(same_bytes(restarted.particles.force, reference.particles.force));
    EXPECT_TRUE(same_bytes(restarted.neighbors().history, reference.neighbors().history));
    EXPECT_EQ(restarted.rng().state(), reference.rng().state());

    // The whole dynamic state agrees too: the two checkpoints are the same bytes.
    std::stringstream a, b;
    reference.save(a);
    restarted.save(b);
    EXPECT_TRUE(a.str() == b.str());
}

TEST(Restart, SaveLoadIntoAFreshSystemContinuesBitIdentically) {
    SystemSettings s = test::box_settings();
    s.threads = 1;
    expect_restart_continues_bit_identically(s);
}

// The half-skins of the list in force are part of the checkpoint: resumed, the rebuilds come at
// the same steps.
TEST(Restart, SaveLoadContinuesBitIdenticallyWithSpeedSkins) {
    SystemSettings s = test::box_settings();
    s.threads = 1;
    s.skin_speed_time_s = 100 * s.time_step_s;
    s.skin_max_factor = 4.0;
    expect_restart_continues_bit_identically(s);
}

// The checkpoint of a box of ten particles after `steps` steps, and the box it was made in.
std::string small_box_checkpoint(const test::BoxSpec& box, long long steps) {
    System sys(test::box_settings());
    test::add_box_materials_and_walls(sys, box);
    test::add_box_particles(sys, box);
    sys.run(steps);
    std::stringstream checkpoint;
    sys.save(checkpoint);
    return checkpoint.str();
}

TEST(Restart, LoadRejectsACheckpointForADifferentWallSetUp) {
    test::BoxSpec box;
    box.count = 10;
    const SystemSettings s = test::box_settings();
    std::stringstream checkpoint(small_box_checkpoint(box, 10));

    System no_walls(s);
    no_walls.materials.add_type("grain", {5e6, 0.25, 2500});
    EXPECT_THROW(no_walls.load(checkpoint), std::runtime_error);

    std::stringstream truncated(checkpoint.str().substr(0, checkpoint.str().size() / 2));
    System other(s);
    test::add_box_materials_and_walls(other, box);
    EXPECT_THROW(other.load(truncated), std::runtime_error);
}

TEST(Restart, ACheckpointOfAnotherFormatIsRefusedByName) {
    test::BoxSpec box;
    box.count = 10;
    const SystemSettings s = test::box_settings();
    std::string bytes = small_box_checkpoint(box, 0);
    bytes[4] = static_cast<char>(bytes[4] + 1);   // the format number follows the 4-byte "GSYS" tag
    std::stringstream other_format(bytes);
    System fresh(s);
    test::add_box_materials_and_walls(fresh, box);
    try {
        fresh.load(other_format);
        FAIL() << "a checkpoint of another format was read";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("written by another build"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace granary::dem
