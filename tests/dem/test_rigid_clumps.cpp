// Rigid clumps of spheres: mass properties of the rows, torque-free rotation, momentum in
// collisions, resting on a floor, removal as a whole, insertion, restart and thread counts.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <sstream>

#include "dem/insertion.hpp"
#include "dem/system.hpp"

namespace granary::dem {
namespace {

constexpr double kDensity = 1348.0;

TEST(ClumpShape, TouchingDimerHasTheVolumeOfItsSphereAndTheParallelAxisMoments) {
    // Aspect ratio 2: two spheres that just touch, so the union is two whole spheres.
    const ClumpShape s = ClumpShape::row(2, 2.0);
    ASSERT_EQ(s.size(), 2);
    const double r = s.member_radius;
    EXPECT_NEAR(2 * (4.0 / 3.0) * std::numbers::pi * r * r * r, std::numbers::pi / 6, 1e-12);
    EXPECT_NEAR(s.member_x[1] - s.member_x[0], 2 * r, 1e-12);
    EXPECT_NEAR(s.inertia_per_mass.x(), 0.4 * r * r, 1e-12);            // about the axis
    EXPECT_NEAR(s.inertia_per_mass.y(), 0.4 * r * r + r * r, 1e-12);    // Steiner: d = r
    EXPECT_DOUBLE_EQ(s.inertia_per_mass.y(), s.inertia_per_mass.z());
    EXPECT_NEAR(s.bounding_radius, 2 * r, 1e-12);
}

TEST(ClumpShape, OverlappingDimerMatchesTheLensFormula) {
    // Two unit spheres at distance d overlap in a lens of volume pi (4 + d)(2 - d)^2 / 12.
    const ClumpShape s = ClumpShape::row(2, 1.5);
    const double r = s.member_radius, d = (s.member_x[1] - s.member_x[0]) / r;
    EXPECT_NEAR(d, 1.0, 1e-12);  // aspect ratio (2 + d) / 2
    const double unit_volume = 2 * (4.0 / 3.0) * std::numbers::pi - std::numbers::pi * (4 + d) * (2 - d) * (2 - d) / 12;
    EXPECT_NEAR(unit_volume * r * r * r, std::numbers::pi / 6, 1e-12);
    EXPECT_GT(s.inertia_per_mass.y(), s.inertia_per_mass.x());  // elongated: harder to tumble than to spin
}

TEST(ClumpShape, AspectRatioOneIsTheSphereAndDisconnectedRowsAreRefused) {
    const ClumpShape sphere = ClumpShape::row(2, 1.0);
    EXPECT_EQ(sphere.size(), 1);
    EXPECT_DOUBLE_EQ(sphere.member_radius, 0.5);
    EXPECT_DOUBLE_EQ(sphere.inertia_per_mass.x(), 0.1);
    EXPECT_THROW(ClumpShape::row(2, 2.5), std::invalid_argument);
    EXPECT_THROW(ClumpShape::row(3, 3.01), std::invalid_argument);
    EXPECT_THROW(ClumpShape::row(2, 0.9), std::invalid_argument);
    EXPECT_NO_THROW(ClumpShape::row(3, 2.5));
}

struct ClumpWorld {
    std::unique_ptr<System> sys;
    int grain = 0, floor_type = 0;
};

ClumpWorld make_world(Vec3 gravity, int threads = 1, int lanes = 1, double dt = 2e-6) {
    const double restitution = 0.5;
    SystemSettings s;
    s.time_step_s = dt;
    s.gravity_m_s2 = gravity;
    s.rolling = RollingModel::epsd2;
    s.skin_m = 0.3e-3;
    s.threads = threads;
    s.force_lanes = lanes;
    s.adapt_threads = false;
    ClumpWorld w{std::make_unique<System>(s)};
    w.grain = w.sys->materials.add_type("grain", {2.5e7, 0.25, kDensity});
    w.floor_type = w.sys->materials.add_type("floor", {2.5e7, 0.25, kDensity});
    w.sys->materials.set_pair(w.grain, w.grain, {restitution, 0.4, 0.3});
    w.sys->materials.set_pair(w.grain, w.floor_type, {restitution, 0.4, 0.3});
    return w;
}

Vec3 total_momentum(const System& sys) {
    Vec3 p = Vec3::Zero();
    for (std::size_t c = 0; c < sys.clumps.size(); ++c) p += sys.clumps.mass[c] * sys.clumps.velocity[c];
    return p;
}

Vec3 total_angular_momentum(const System& sys) {  // about the origin
    Vec3 l = Vec3::Zero();
    const RigidClumps& c = sys.clumps;
    for (std::size_t k = 0; k < c.size(); ++k)
        l += c.angular_momentum[k] + c.position[k].cross(c.mass[k] * c.velocity[k]);
    return l;
}

TEST(RigidClumps, TorqueFreeTrimerKeepsItsAngularMomentumEnergyAndShape) {
    ClumpWorld w = make_world(Vec3::Zero());
    System& sys = *w.sys;
    const int shape = sys.add_clump_shape(ClumpShape::row(3, 2.4));
    sys.add_clump(shape, 3.68e-3, Vec3::Zero(), Vec3(0.01, 0, 0),
                  Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized())), w.grain);
    sys.clumps.angular_momentum[0] = Vec3(2e-9, -1e-9, 3e-9);  // about no principal axis: it tumbles
    sys.step();
    const Vec3 l0 = sys.clumps.angular_momentum[0];
    const double e0 = sys.kinetic_energy();
    const double span0 = (sys.particles.position[0] - sys.particles.position[2]).norm();
    double max_energy_error = 0.0;
    for (int k = 0; k < 20000; ++k) {
        sys.step();
        max_energy_error = std::max(max_energy_error, std::abs(sys.kinetic_energy() - e0) / e0);
    }
    EXPECT_LT((sys.clumps.angular_momentum[0] - l0).norm(), 1e-20);  // no torque: L is never touched
    EXPECT_LT(max_energy_error, 1e-9) << "the axis precesses about L: e.L and the energy are kept";
    EXPECT_NEAR(sys.clumps.orientation[0].norm(), 1.0, 1e-12);
    EXPECT_LT((sys.clumps.orientation[0] * Vec3::UnitX() - sys.clumps.axis[0]).norm(), 1e-15);
    EXPECT_GT(std::abs(sys.clumps.orientation[0].angularDistance(
                  Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized())))), 0.1)
        << "it turned";
    EXPECT_NEAR((sys.particles.position[0] - sys.particles.position[2]).norm(), span0, 1e-15);
    EXPECT_GT((sys.clumps.angular_velocity[0].normalized() - l0.normalized()).norm(), 1e-3)
        << "a tumbling body's spin is not parallel to L";
    EXPECT_EQ(sys.contact_count(), 0) << "members of one clump never touch each other";
}

TEST(RigidClumps, TwoDimersCollidingKeepLinearAndAngularMomentum) {
    ClumpWorld w = make_world(Vec3::Zero());
    System& sys = *w.sys;
    const int shape = sys.add_clump_shape(ClumpShape::row(2, 1.8));
    const double d = 3.68e-3;
    sys.add_clump(shape, d, Vec3(-1.2 * d, 0.2 * d, 0), Vec3(0.5, 0, 0), Eigen::Quaterniond::Identity(), w.grain);
    sys.add_clump(shape, d, Vec3(1.2 * d, -0.2 * d, 0.1 * d), Vec3(-0.5, 0, 0),
                  Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Vec3::UnitZ())), w.grain);
    sys.step();
    const Vec3 p0 = total_momentum(sys), l0 = total_angular_momentum(sys);
    const double e0 = sys.kinetic_energy();
    int touching_steps = 0;
    for (int k = 0; k < 20000; ++k) {
        sys.step();
        touching_steps += sys.contact_count() > 0;
    }
    EXPECT_GT(touching_steps, 10) << "the dimers must have collided";
    EXPECT_LT((total_momentum(sys) - p0).norm(), 1e-15);  // each clump carries about 2e-5 kg m/s
    EXPECT_LT((total_angular_momentum(sys) - l0).norm(), 1e-9 * l0.norm() + 1e-18);
    EXPECT_LT(sys.kinetic_energy(), 0.9 * e0) << "restitution 0.5 dissipates";
    const double spin = sys.clumps.angular_velocity[0].norm() + sys.clumps.angular_velocity[1].norm();
    EXPECT_GT(spin, 1.0) << "an off-centre hit sets the dimers turning [rad/s]";
}

TEST(RigidClumps, DimerDroppedTiltedComesToRestLyingOnTheFloor) {
    ClumpWorld w = make_world(Vec3(0, 0, -9.81));
    System& sys = *w.sys;
    sys.add_wall(std::make_unique<PlaneWall>(w.floor_type, "floor", Vec3::Zero(), Vec3::UnitZ(), false));
    const int shape = sys.add_clump_shape(ClumpShape::row(2, 1.8));
    const double d = 3.68e-3;
    sys.add_clump(shape, d, Vec3(0, 0, 1.5 * d), Vec3::Zero(), Eigen::Quaterniond(Eigen::AngleAxisd(0.6, Vec3::UnitY())),
                  w.grain);
    sys.run(300000);  // 0.6 s
    const double r = sys.particles.radius[0];
    EXPECT_LT(sys.kinetic_energy(), 1e-12);
    for (int m = 0; m < 2; ++m) EXPECT_NEAR(sys.particles.position[m].z(), r, 0.02 * r) << "member " << m;
    // Weight carried by the floor: the members' forces balance gravity.
    EXPECT_NEAR(sys.clumps.force[0].norm(), 0.0, 1e-3 * sys.clumps.mass[0] * 9.81);
}

class RemoveBelow : public StepHook {
public:
    explicit RemoveBelow(double z) : z_(z) {}
    void select_removals(const System& s, std::vector<char>& flags) override {
        for (std::size_t i = 0; i < s.particles.size(); ++i)
            if (s.particles.position[i].z() < z_) flags[i] = 1;
    }

private:
    double z_;
};

TEST(RigidClumps, AClumpIsRemovedWholeWhenOneMemberIsFlagged) {
    ClumpWorld w = make_world(Vec3(0, 0, -9.81));
    System& sys = *w.sys;
    const int shape = sys.add_clump_shape(ClumpShape::row(2, 1.8));
    const double d = 3.68e-3;
    // A vertical dimer falls through z = 0 with its lower member first; a horizontal one stays above.
    sys.add_clump(shape, d, Vec3(0, 0, 0.6 * d), Vec3(0, 0, -1), Eigen::Quaterniond(Eigen::AngleAxisd(
                      std::numbers::pi / 2, Vec3::UnitY())), w.grain);
    sys.add_clump(shape, d, Vec3(5 * d, 0, 5 * d), Vec3::Zero(), Eigen::Quaterniond::Identity(), w.grain);
    sys.add_particle(Vec3(-5 * d, 0, 5 * d), Vec3::Zero(), 0.5 * d, w.grain);
    RemoveBelow hook(0.0);
    sys.add_hook(&hook);
    while (sys.clumps.size() == 2 && sys.step_count() < 10000) sys.step();
    ASSERT_EQ(sys.clumps.size(), 1u);
    EXPECT_EQ(sys.particles.size(), 3u) << "both members of the fallen dimer went, the other dimer and the sphere stay";
    for (std::size_t i = 0; i < sys.particles.size(); ++i)
        EXPECT_EQ(sys.particles.clump[i], sys.particles.is_member(i) ? 0 : -1);
    sys.run(100);  // the renumbered clump still moves its members, rigidly
    std::vector<Vec3> members;
    for (std::size_t i = 0; i < sys.particles.size(); ++i)
        if (sys.particles.is_member(i)) members.push_back(sys.particles.position[i]);
    ASSERT_EQ(members.size(), 2u);
    const ClumpShape& s = sys.clumps.shapes[shape];
    EXPECT_NEAR((members[0] - members[1]).norm(), (s.member_x[1] - s.member_x[0]) * d, 1e-12);
    EXPECT_LT(members[0].z(), 5 * d) << "and it falls";
}

struct Pile {
    ClumpWorld w;
    std::vector<InsertionSpecies> species;
};

Pile pour_pile(int threads, int lanes, long long steps) {
    Pile pile{make_world(Vec3(0, 0, -9.81), threads, lanes, 5e-6), {}};
    System& sys = *pile.w.sys;
    sys.add_wall(std::make_unique<PlaneWall>(pile.w.floor_type, "floor", Vec3::Zero(), Vec3::UnitZ(), false));
    sys.add_wall(std::make_unique<CylinderWall>(pile.w.floor_type, "side", 0.0, 0.0, 0.012, 0.0, 0.1));
    InsertionSpecies coarse{pile.w.grain, kDensity, 3.68e-3, DiameterDistribution::single, 0, 0, 0.004};
    coarse.clump_shape = sys.add_clump_shape(ClumpShape::row(2, 1.6));
    InsertionSpecies fines{pile.w.grain, kDensity, 1.7e-3, DiameterDistribution::single, 0, 0, 0.001};
    fines.clump_shape = sys.add_clump_shape(ClumpShape::row(3, 2.2));
    pile.species = {coarse, fines};
    std::deque<PlannedParticle> plan = plan_insertion(pile.species, sys.rng());
    const RegionInserter inserter(CylinderRegion{0, 0, 0.0115, 0.002, 0.06}, Vec3(0, 0, -0.5));
    while (!plan.empty() && sys.step_count() < steps) {
        inserter.insert(sys, plan, 40, pile.species);
        sys.run(1000);
    }
    sys.run(std::max(0LL, steps - sys.step_count()));
    return pile;
}

TEST(RigidClumps, InsertedClumpsReachTheTargetMassWithoutOverlapsAndSettle) {
    Pile pile = pour_pile(1, 1, 80000);  // 0.4 s
    const System& sys = *pile.w.sys;
    EXPECT_NEAR(sys.particles.total_mass(), 0.005, 0.0001) << "the members' shares sum to the clumps' masses";
    double clump_mass = 0.0;
    for (double m : sys.clumps.mass) clump_mass += m;
    EXPECT_NEAR(clump_mass, sys.particles.total_mass(), 1e-15);
    EXPECT_GT(sys.clumps.size(), 100u);
    // Settled: no member far inside another clump's member (overlaps stay small, Hertz-like).
    double worst = 0.0;
    const ParticleStore& p = sys.particles;
    for (std::size_t i = 0; i < p.size(); ++i)
        for (std::size_t j = i + 1; j < p.size(); ++j) {
            if (p.clump[i] == p.clump[j]) continue;
            const double overlap = p.radius[i] + p.radius[j] - (p.position[i] - p.position[j]).norm();
            worst = std::max(worst, overlap / std::min(p.radius[i], p.radius[j]));
        }
    EXPECT_LT(worst, 0.05);
    EXPECT_LT(sys.kinetic_energy() / static_cast<double>(sys.clumps.size()), 1e-8);
}

TEST(RigidClumps, ResultsAreBitIdenticalForOneOrTwoThreadsAndAcrossARestart) {
    const Pile one = pour_pile(1, 2, 10000);
    const Pile two = pour_pile(2, 2, 10000);
    const System& a = *one.w.sys;
    const System& b = *two.w.sys;
    ASSERT_EQ(a.particles.size(), b.particles.size());
    for (std::size_t i = 0; i < a.particles.size(); ++i) ASSERT_EQ(a.particles.position[i], b.particles.position[i]);

    // Restart: save at 10 000 steps, continue 5 000 in a fresh system, compare with straight on.
    Pile straight = pour_pile(1, 2, 10000);
    std::stringstream checkpoint;
    straight.w.sys->save(checkpoint);
    straight.w.sys->run(5000);
    Pile resumed{make_world(Vec3(0, 0, -9.81), 1, 2, 5e-6), {}};
    System& r = *resumed.w.sys;
    r.add_wall(std::make_unique<PlaneWall>(resumed.w.floor_type, "floor", Vec3::Zero(), Vec3::UnitZ(), false));
    r.add_wall(std::make_unique<CylinderWall>(resumed.w.floor_type, "side", 0.0, 0.0, 0.012, 0.0, 0.1));
    r.load(checkpoint);
    r.run(5000);
    const System& s = *straight.w.sys;
    ASSERT_EQ(r.clumps.size(), s.clumps.size());
    for (std::size_t c = 0; c < s.clumps.size(); ++c) {
        ASSERT_EQ(r.clumps.position[c], s.clumps.position[c]);
        ASSERT_EQ(r.clumps.axis[c], s.clumps.axis[c]);
        ASSERT_EQ(r.clumps.orientation[c].coeffs(), s.clumps.orientation[c].coeffs());
    }
}

}  // namespace
}  // namespace granary::dem
