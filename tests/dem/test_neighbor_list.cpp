// Neighbour list: against brute force on polydisperse clouds (size ratio 4), the Verlet skin
// guarantee, and contact histories that survive rebuilds and the re-sorting of particles.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "contact_test_support.hpp"
#include "dem/neighbor_list.hpp"
#include "dem/particles.hpp"
#include "dem/rng.hpp"
#include "dem/system.hpp"

namespace granary::dem {
namespace {

using IdPair = std::pair<std::int64_t, std::int64_t>;  // (smaller id, larger id)

IdPair key(std::int64_t a, std::int64_t b) { return a < b ? IdPair{a, b} : IdPair{b, a}; }

// A cloud in a cube with radii uniform in [r, 4r] (or only the two extremes: bimodal).
ParticleStore random_cloud(int n, double r_min, double ratio, double box, bool bimodal,
                           std::uint64_t seed) {
    ParticleStore p;
    Rng rng(seed);
    for (int i = 0; i < n; ++i) {
        const double r = bimodal ? (rng.uniform() < 0.8 ? r_min : ratio * r_min)
                                 : rng.uniform(r_min, ratio * r_min);
        p.add(Vec3(rng.uniform(0, box), rng.uniform(0, box), rng.uniform(0, box)), Vec3::Zero(), r, 0, 2500);
    }
    return p;
}

// Pairs closer than r_i + r_j + extra, by brute force.
std::set<IdPair> brute_force(const ParticleStore& p, double extra) {
    std::set<IdPair> out;
    for (std::size_t i = 0; i < p.size(); ++i)
        for (std::size_t j = i + 1; j < p.size(); ++j) {
            const double cut = p.radius[i] + p.radius[j] + extra;
            if ((p.position[i] - p.position[j]).squaredNorm() < cut * cut) out.insert(key(p.id[i], p.id[j]));
        }
    return out;
}

// The list's pairs by id; fails on a duplicate or a self pair.
std::multiset<IdPair> listed(const NeighborList& nl, const ParticleStore& p) {
    std::multiset<IdPair> out;
    for (std::size_t i = 0; i + 1 < nl.first.size(); ++i)
        for (std::int32_t k = nl.first[i]; k < nl.first[i + 1]; ++k) {
            EXPECT_NE(static_cast<std::int32_t>(i), nl.partner[k]);
            out.insert(key(p.id[i], p.id[nl.partner[k]]));
        }
    return out;
}

struct CloudCase {
    const char* name;
    double skin_fraction;  // of r_min
    bool bimodal;
};

class NeighborListCloud : public ::testing::TestWithParam<CloudCase> {};

TEST_P(NeighborListCloud, FindsEveryPairWithinCutoffExactlyOnceLikeBruteForce) {
    const double r_min = 1e-3, ratio = 4.0;
    const double skin = GetParam().skin_fraction * r_min;
    // 3000 grains at about 35 % solid fraction: many overlaps, many across the size range.
    ParticleStore p = random_cloud(3000, r_min, ratio, 0.045, GetParam().bimodal, 11);
    NeighborList nl(skin);
    const std::vector<std::int32_t> order = nl.build(p);

    // The build sorted the particles: order is a permutation and p.id follows it.
    std::vector<std::int32_t> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t k = 0; k < sorted.size(); ++k) ASSERT_EQ(sorted[k], static_cast<std::int32_t>(k));
    for (std::size_t k = 0; k < order.size(); ++k) ASSERT_EQ(p.id[k], order[k]);

    const std::multiset<IdPair> got = listed(nl, p);
    const std::set<IdPair> within = brute_force(p, skin);
    const std::set<IdPair> overlapping = brute_force(p, 0.0);
    const std::set<IdPair> got_unique(got.begin(), got.end());
    EXPECT_EQ(got.size(), got_unique.size()) << "a pair is listed twice";
    EXPECT_EQ(got_unique, within);
    int overlaps_found = 0, across_sizes = 0;
    for (const IdPair& q : overlapping) {
        EXPECT_EQ(got.count(q), 1u);
        overlaps_found += static_cast<int>(got.count(q));
    }
    // Owner rule: each pair sits with its larger particle (ties: lower id).
    for (std::size_t i = 0; i + 1 < nl.first.size(); ++i)
        for (std::int32_t k = nl.first[i]; k < nl.first[i + 1]; ++k) {
            const std::int32_t j = nl.partner[k];
            EXPECT_TRUE(p.radius[i] > p.radius[j] || (p.radius[i] == p.radius[j] && p.id[i] < p.id[j]));
            if (p.radius[i] > 2.5 * p.radius[j]) ++across_sizes;
        }
    std::printf("[neighbour list] %s: %zu pairs within cut-off, %zu overlapping, %d with size ratio > 2.5\n",
                GetParam().name, within.size(), overlapping.size(), across_sizes);
    EXPECT_EQ(overlaps_found, static_cast<int>(overlapping.size()));
    EXPECT_GT(overlapping.size(), 500u);
    EXPECT_GT(across_sizes, 50);
}

INSTANTIATE_TEST_SUITE_P(Clouds, NeighborListCloud,
                         ::testing::Values(CloudCase{"uniform_radii_skin", 0.5, false},
                                           CloudCase{"uniform_radii_no_skin", 0.0, false},
                                           CloudCase{"bimodal_radii_skin", 0.5, true}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(NeighborList, KeepsEveryContactListedUntilSomeParticleMovesHalfTheSkin) {
    const double r_min = 1e-3, skin = 0.4e-3;
    ParticleStore p = random_cloud(2000, r_min, 4.0, 0.04, false, 5);
    NeighborList nl(skin);
    nl.build(p);
    EXPECT_FALSE(nl.needs_rebuild(p));
    // Move every particle by just under skin/2 in a random direction: no rebuild is due and
    // every pair now overlapping must already be in the list.
    Rng rng(99);
    const std::vector<Vec3> at_build = p.position;
    for (Vec3& x : p.position) {
        Vec3 d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        x += 0.499 * skin * d.normalized();
    }
    EXPECT_FALSE(nl.needs_rebuild(p));
    const std::multiset<IdPair> got = listed(nl, p);
    const std::set<IdPair> overlapping = brute_force(p, 0.0);
    for (const IdPair& q : overlapping) EXPECT_EQ(got.count(q), 1u);
    // One particle a little further: now a rebuild is due.
    p.position[17] = at_build[17] + Vec3(0.51 * skin, 0, 0);
    EXPECT_TRUE(nl.needs_rebuild(p));
}

TEST(NeighborList, CarriesHistoriesOverByIdAcrossRebuildAndResorting) {
    const double r_min = 1e-3;
    ParticleStore p = random_cloud(1500, r_min, 4.0, 0.035, false, 3);
    NeighborList nl(0.3e-3);
    nl.build(p);
    // Tag every listed pair with a history unique to its ids.
    std::map<IdPair, ContactHistory> tagged;
    for (std::size_t i = 0; i + 1 < nl.first.size(); ++i)
        for (std::int32_t k = nl.first[i]; k < nl.first[i + 1]; ++k) {
            const std::int64_t a = p.id[i], b = p.id[nl.partner[k]];
            ContactHistory h;
            h.shear_displacement = Vec3(1e-6 * a, 1e-6 * b, 1e-9 * (a + b));
            h.rolling_torque = Vec3(b, -a, 1.0);
            nl.history[k] = h;
            nl.live[k] = 1;  // (the list's invariant: live[k] == 0 only for a zero history)
            tagged[IdPair{a, b}] = h;  // (owner id, partner id)
        }
    ASSERT_GT(tagged.size(), 1000u);
    // Shuffle the store (as a removal or an insertion would), move everyone a little and
    // grow the bounding box so the grid, the cells and the sorted order all change.
    std::vector<std::int32_t> shuffle(p.size());
    for (std::size_t k = 0; k < shuffle.size(); ++k) shuffle[k] = static_cast<std::int32_t>(shuffle.size() - 1 - k);
    const std::vector<std::int64_t> ids_before_shuffle = p.id;
    p.permute(shuffle);
    for (Vec3& x : p.position) x += Vec3(0.1e-3, -0.05e-3, 0.02e-3);
    p.add(Vec3(0.2, 0.2, 0.2), Vec3::Zero(), r_min, 0, 2500);
    nl.build(p);
    EXPECT_NE(p.id, ids_before_shuffle);

    std::size_t carried = 0, still_listed = 0;
    for (std::size_t i = 0; i + 1 < nl.first.size(); ++i)
        for (std::int32_t k = nl.first[i]; k < nl.first[i + 1]; ++k) {
            const auto it = tagged.find(IdPair{p.id[i], p.id[nl.partner[k]]});
            if (it == tagged.end()) {
                EXPECT_TRUE(nl.history[k].empty());  // a new pair starts fresh
                continue;
            }
            ++still_listed;
            EXPECT_EQ(nl.history[k].shear_displacement, it->second.shear_displacement);
            EXPECT_EQ(nl.history[k].rolling_torque, it->second.rolling_torque);
            carried += nl.history[k].shear_displacement == it->second.shear_displacement;
        }
    EXPECT_GT(still_listed, 0.9 * tagged.size());
    EXPECT_EQ(carried, still_listed);
}

TEST(NeighborList, GrainsFarOutOfTheBedNeitherCoarsenTheGridNorLosePairs) {
    const double r_min = 1e-3, skin = 0.2e-3;
    ParticleStore p = random_cloud(3000, r_min, 4.0, 0.045, false, 11);
    // Flung out: one 1 km above, two touching each other 500 m to the side, one at 1e25 m.
    p.add(Vec3(0.02, 0.02, 1000.0), Vec3::Zero(), r_min, 0, 2500);
    p.add(Vec3(-500.0, 0.01, 0.01), Vec3::Zero(), r_min, 0, 2500);
    p.add(Vec3(-500.0 + 1.5 * r_min, 0.01, 0.01), Vec3::Zero(), r_min, 0, 2500);
    p.add(Vec3(0.01, 1e25, 0.01), Vec3::Zero(), r_min, 0, 2500);
    NeighborList nl(skin);
    nl.build(p);
    EXPECT_EQ(nl.grid_cell_m(), 2.0 * r_min + skin) << "the bed keeps cells of its own size";
    const std::multiset<IdPair> got = listed(nl, p);
    const std::set<IdPair> within = brute_force(p, skin);
    EXPECT_EQ(got.size(), within.size()) << "a pair is listed twice";
    EXPECT_EQ(std::set<IdPair>(got.begin(), got.end()), within);
    EXPECT_EQ(got.count(key(3001, 3002)), 1u) << "the two strays touch";

    // A cloud sparse throughout (a falling stream) keeps its whole box and coarser cells.
    ParticleStore sparse = random_cloud(500, r_min, 4.0, 2.0, false, 12);
    NeighborList wide(skin);
    wide.build(sparse);
    EXPECT_GT(wide.grid_cell_m(), 2.0 * r_min + skin);
    const std::multiset<IdPair> got_sparse = listed(wide, sparse);
    EXPECT_EQ(std::set<IdPair>(got_sparse.begin(), got_sparse.end()), brute_force(sparse, skin));
}

TEST(NeighborList, BuildsForAnEmptyStoreAndASingleParticle) {
    ParticleStore p;
    NeighborList nl(1e-3);
    nl.build(p);
    EXPECT_EQ(nl.pair_count(), 0u);
    ASSERT_EQ(nl.first.size(), 1u);
    p.add(Vec3(1, 2, 3), Vec3::Zero(), 1e-3, 0, 2500);
    nl.build(p);
    EXPECT_EQ(nl.pair_count(), 0u);
    EXPECT_EQ(nl.first.size(), 2u);
}

// A silo is set up with its walls before the first insertion: stepping an empty system works.
TEST(NeighborList, SystemStepsWithWallsAndNoParticlesYet) {
    test::BoxSpec box;
    System sys(test::box_settings());
    test::add_box_materials_and_walls(sys, box);
    sys.run(10);
    EXPECT_EQ(sys.rebuild_count(), 1);
    sys.add_particle(Vec3(0.03, 0.03, 0.01), Vec3::Zero(), 2e-3, 0);
    sys.run(10);
    EXPECT_EQ(sys.rebuild_count(), 2);
    EXPECT_LT(sys.particles.velocity[0].z(), 0.0);
}

// Adds one particle during the step, after the drift, as insertion does.
struct AddParticleOnce : StepHook {
    Vec3 where;
    bool done = false;
    void after_drift(System& sys) override {
        if (done) return;
        sys.add_particle(where, Vec3::Zero(), 1e-3, 0);
        done = true;
    }
};

// System level: in a settled pile, every resting contact keeps its shear displacement across a
// neighbour rebuild forced mid-step by an insertion that also re-sorts the store (the new
// particle, below the floor and out of reach, moves the grid origin).
TEST(NeighborList, RestingContactsKeepTheirShearDisplacementAcrossAForcedRebuild) {
    const test::BoxSpec box{.count = 200, .side = 0.03};
    SystemSettings s = test::box_settings();
    s.threads = 1;
    auto make = [&] {
        auto sys = std::make_unique<System>(s);
        test::add_box_materials_and_walls(*sys, box);
        return sys;
    };
    std::unique_ptr<System> settle = make();
    test::add_box_particles(*settle, box);
    settle->run(25000);  // 0.5 s: a static pile
    std::stringstream state;
    settle->save(state);

    // Contacts by (owner id, partner id) with their shear displacement.
    auto contacts = [](const System& sys) {
        std::map<IdPair, Vec3> out;
        const NeighborList& nl = sys.neighbors();
        for (std::size_t i = 0; i + 1 < nl.first.size(); ++i)
            for (std::int32_t k = nl.first[i]; k < nl.first[i + 1]; ++k)
                if (!nl.history[k].empty())
                    out[IdPair{nl.ids_at_build[i], nl.ids_at_build[nl.partner[k]]}] = nl.history[k].shear_displacement;
        return out;
    };

    std::unique_ptr<System> plain = make(), forced = make();
    plain->load(state);
    state.seekg(0);
    forced->load(state);
    const std::map<IdPair, Vec3> before = contacts(*forced);
    const long long builds = forced->rebuild_count();
    const std::vector<std::int64_t> order_before = forced->particles.id;
    Vec3 lo = forced->particles.position[0];
    for (const Vec3& x : forced->particles.position) lo = lo.cwiseMin(x);
    AddParticleOnce insert;
    insert.where = Vec3(lo.x() - 1.3e-3, lo.y() - 0.7e-3, -3e-3);
    forced->add_hook(&insert);
    plain->step();
    forced->step();
    ASSERT_EQ(forced->rebuild_count(), builds + 1);
    ASSERT_EQ(plain->rebuild_count(), builds);
    std::vector<std::int64_t> order_after = forced->particles.id;
    order_after.erase(std::find(order_after.begin(), order_after.end(), 200));
    EXPECT_NE(order_after, order_before) << "the rebuild was meant to re-sort the particles";

    const std::map<IdPair, Vec3> after_plain = contacts(*plain), after_forced = contacts(*forced);
    double max_shear = 0.0, max_change = 0.0;
    for (const auto& [pair, xi] : before) {
        max_shear = std::max(max_shear, xi.norm());
        ASSERT_TRUE(after_forced.count(pair)) << "contact " << pair.first << "-" << pair.second << " lost";
        // The same one-step update as without the rebuild, bit for bit.
        EXPECT_EQ(after_forced.at(pair), after_plain.at(pair));
        max_change = std::max(max_change, (after_forced.at(pair) - xi).norm());
    }
    std::printf("[neighbour list] %zu resting contacts kept across the forced rebuild; max |xi| %.2e m,"
                " max change in the step %.2e m\n",
                before.size(), max_shear, max_change);
    EXPECT_GT(before.size(), 300u);
    EXPECT_GT(max_shear, 1e-7);
    EXPECT_LT(max_change, 1e-3 * max_shear);
    EXPECT_EQ(after_forced.size(), before.size());
}

// ---- Speed-adapted skins -------------------------------------------------------------------

// The half-skin rule of NeighborList::set_speed_skin, written out.
double expected_half_skin(const Vec3& v, double skin, double time_s, double max_factor) {
    return std::min(max_factor * 0.5 * skin, std::max(0.5 * skin, time_s * v.norm()));
}

// A cloud whose grains move at speeds from 0 to 2 m/s in random directions.
ParticleStore moving_cloud(int n, double r_min, double box, std::uint64_t seed) {
    ParticleStore p = random_cloud(n, r_min, 4.0, box, false, seed);
    Rng rng(seed + 1);
    for (Vec3& v : p.velocity) {
        const Vec3 d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        v = rng.uniform(0.0, 2.0) * d.normalized();
    }
    return p;
}

// The speed-skin list of the tests below: skin 0.4 mm, T = 1 ms, cap 4 (a grain at 0.8 m/s or more).
constexpr double kSkin = 0.4e-3, kSkinTime = 1e-3, kMaxFactor = 4.0;
NeighborList built_with_speed_skins(ParticleStore& p) {
    NeighborList nl(kSkin);
    nl.set_speed_skin(kSkinTime, kMaxFactor);
    nl.build(p);
    return nl;
}

TEST(NeighborList, SpeedSkinsListEveryPairWithinItsOwnCutoffOnceOwnedByTheLargerRadiusPlusSkin) {
    const double r_min = 1e-3, skin = kSkin, time_s = kSkinTime, max_factor = kMaxFactor;
    ParticleStore p = moving_cloud(3000, r_min, 0.045, 21);
    const NeighborList nl = built_with_speed_skins(p);

    std::set<IdPair> within;
    int base = 0, capped = 0;
    ASSERT_EQ(nl.half_skin.size(), p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
        const double h = expected_half_skin(p.velocity[i], skin, time_s, max_factor);
        ASSERT_EQ(nl.half_skin[i], h);
        base += h == 0.5 * skin;
        capped += h == max_factor * 0.5 * skin;
        for (std::size_t j = i + 1; j < p.size(); ++j) {
            const double cut = p.radius[i] + p.radius[j] + (nl.half_skin[i] + nl.half_skin[j]);
            if ((p.position[i] - p.position[j]).squaredNorm() < cut * cut) within.insert(key(p.id[i], p.id[j]));
        }
    }
    const std::multiset<IdPair> got = listed(nl, p);
    EXPECT_EQ(got.size(), std::set<IdPair>(got.begin(), got.end()).size()) << "a pair is listed twice";
    EXPECT_EQ(std::set<IdPair>(got.begin(), got.end()), within);
    EXPECT_GT(within.size(), brute_force(p, skin).size()) << "faster grains reach further";
    int owned_by_smaller = 0;
    for (std::size_t i = 0; i + 1 < nl.first.size(); ++i)
        for (std::int32_t k = nl.first[i]; k < nl.first[i + 1]; ++k) {
            const std::int32_t j = nl.partner[k];
            const double a_i = p.radius[i] + nl.half_skin[i], a_j = p.radius[j] + nl.half_skin[j];
            EXPECT_GE(a_i, a_j);
            owned_by_smaller += p.radius[i] < p.radius[j];
        }
    std::printf("[neighbour list] speed skins: %zu pairs, %d grains at the base half-skin, %d at the cap,"
                " %d pairs owned by the smaller grain\n",
                within.size(), base, capped, owned_by_smaller);
    EXPECT_GT(base, 100);
    EXPECT_GT(capped, 100);
    EXPECT_GT(owned_by_smaller, 10);
}

TEST(NeighborList, WithSpeedSkinsEachGrainMayMoveItsOwnHalfSkinBeforeARebuild) {
    const double r_min = 1e-3, skin = kSkin, max_factor = kMaxFactor;
    ParticleStore p = moving_cloud(2000, r_min, 0.04, 7);
    const NeighborList nl = built_with_speed_skins(p);
    // Every grain moves just under its own half-skin: no rebuild, every overlap listed.
    Rng rng(3);
    const std::vector<Vec3> at_build = p.position;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const Vec3 d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        p.position[i] += 0.999 * nl.half_skin[i] * d.normalized();
    }
    EXPECT_FALSE(nl.needs_rebuild(p));
    const std::multiset<IdPair> got = listed(nl, p);
    for (const IdPair& q : brute_force(p, 0.0)) EXPECT_EQ(got.count(q), 1u);
    // A capped grain past skin/2 but within its own half-skin: still none; past it: due.
    const auto fast = static_cast<std::size_t>(
        std::find(nl.half_skin.begin(), nl.half_skin.end(), max_factor * 0.5 * skin) - nl.half_skin.begin());
    ASSERT_LT(fast, p.size());
    p.position[fast] = at_build[fast] + Vec3(3.0 * 0.5 * skin, 0, 0);
    EXPECT_FALSE(nl.needs_rebuild(p));
    p.position[fast] = at_build[fast] + Vec3(1.01 * max_factor * 0.5 * skin, 0, 0);
    EXPECT_TRUE(nl.needs_rebuild(p));
}

// Two equal grains in contact: the faster owns the pair. When the other becomes the faster,
// the pair changes owner at the next build and its history follows, seen from the new owner.
TEST(NeighborList, AContactThatChangesOwnerKeepsItsHistoryNegated) {
    const double r = 1e-3;
    ParticleStore p;
    p.add(Vec3(0, 0, 0), Vec3(0.0, 0.0, 0.0), r, 0, 2500);
    p.add(Vec3(1.9e-3, 0, 0), Vec3(0.0, 0.5, 0.0), r, 0, 2500);  // id 1, the faster
    NeighborList nl = built_with_speed_skins(p);
    ASSERT_EQ(nl.pair_count(), 1u);
    const std::size_t owner = nl.partner[0] == 0 ? 1 : 0;
    ASSERT_EQ(nl.first[owner + 1] - nl.first[owner], 1);
    EXPECT_EQ(p.id[owner], 1);
    ContactHistory h;
    h.shear_displacement = Vec3(1e-6, -2e-6, 3e-7);
    h.rolling_torque = Vec3(4e-5, 0.0, -5e-5);
    nl.history[0] = h;
    nl.live[0] = 1;

    for (std::size_t i = 0; i < p.size(); ++i) p.velocity[i] = p.id[i] == 0 ? Vec3(0.0, 0.0, 0.7) : Vec3::Zero();
    nl.build(p);
    ASSERT_EQ(nl.pair_count(), 1u);
    const std::size_t new_owner = nl.partner[0] == 0 ? 1 : 0;
    EXPECT_EQ(p.id[new_owner], 0);
    EXPECT_EQ(nl.history[0].shear_displacement, Vec3(-1e-6, 2e-6, -3e-7));
    EXPECT_EQ(nl.history[0].rolling_torque, Vec3(-4e-5, -0.0, 5e-5));
    EXPECT_EQ(nl.live[0], 1);

    // And back, with a third build: the original history again, bit for bit.
    for (std::size_t i = 0; i < p.size(); ++i) p.velocity[i] = p.id[i] == 1 ? Vec3(0.0, 0.5, 0.0) : Vec3::Zero();
    nl.build(p);
    EXPECT_EQ(nl.history[0].shear_displacement, h.shear_displacement);
    EXPECT_EQ(nl.history[0].rolling_torque, h.rolling_torque);
}

TEST(NeighborList, SpeedSkinSettingsOutsideTheirRangeAreRefused) {
    NeighborList nl(1e-3);
    EXPECT_THROW(nl.set_speed_skin(-1e-3, 4.0), std::invalid_argument);
    EXPECT_THROW(nl.set_speed_skin(1e-3, 0.5), std::invalid_argument);
    EXPECT_THROW(nl.set_speed_skin(std::nan(""), 4.0), std::invalid_argument);
    EXPECT_NO_THROW(nl.set_speed_skin(0.0, 1.0));
}

}  // namespace
}  // namespace granary::dem
