#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dem/insertion.hpp"

using namespace granary::dem;

namespace {
double sphere_mass(double d, double rho) { return rho * std::numbers::pi / 6.0 * d * d * d; }

std::vector<InsertionSpecies> thesis_binary(double coarse_kg, double fines_kg) {
    std::vector<InsertionSpecies> s(2);
    s[0] = {0, 1348.0, 0.00368, DiameterDistribution::single, 0, 0, coarse_kg};
    s[1] = {1, 1348.0, 0.0017, DiameterDistribution::single, 0, 0, fines_kg};
    return s;
}
}  // namespace

TEST(Insertion, MassFractionsBecomeNumberFractionsAsInLiggghts) {
    // w_k = (f_k/m_k) / sum(f_l/m_l): 30 % fines by mass at DR 2.16 is 82 % fines by number.
    const double mc = sphere_mass(0.00368, 1348), mf = sphere_mass(0.0017, 1348);
    const std::vector<double> w = number_fractions({0.7, 0.3}, {mc, mf});
    const double ratio = (0.3 / mf) / (0.7 / mc);
    EXPECT_NEAR(w[1] / w[0], ratio, 1e-12 * ratio);
    EXPECT_NEAR(w[0] + w[1], 1.0, 1e-15);
    EXPECT_NEAR(w[1], ratio / (1 + ratio), 1e-12);
    // Total count = floor(target / sum(w m)).
    const long long n = liggghts_particle_count(1.0, w, {mc, mf});
    EXPECT_EQ(n, static_cast<long long>(std::floor(1.0 / (w[0] * mc + w[1] * mf))));
}

TEST(Insertion, PlanReachesEachSpeciesMassWithinOneParticle) {
    Rng rng(7);
    const auto species = thesis_binary(0.7, 0.3);
    const auto plan = plan_insertion(species, rng);
    double mass[2] = {0, 0};
    for (const PlannedParticle& p : plan) mass[p.species] += sphere_mass(2 * p.radius_m, 1348);
    EXPECT_LE(std::abs(mass[0] - 0.7), 0.5 * sphere_mass(0.00368, 1348) + 1e-15);
    EXPECT_LE(std::abs(mass[1] - 0.3), 0.5 * sphere_mass(0.0017, 1348) + 1e-15);
}

TEST(Insertion, PlanIsShuffledAndReproducible) {
    Rng a(3), b(3);
    const auto species = thesis_binary(0.05, 0.05);
    const auto pa = plan_insertion(species, a), pb = plan_insertion(species, b);
    ASSERT_EQ(pa.size(), pb.size());
    int switches = 0;
    for (std::size_t k = 0; k < pa.size(); ++k) {
        EXPECT_EQ(pa[k].species, pb[k].species);
        if (k > 0 && pa[k].species != pa[k - 1].species) ++switches;
    }
    EXPECT_GT(switches, 10);  // not species-sorted
}

TEST(Insertion, SieveCutDiametersStayInsideTheCutAndMatchTheirMeanMass) {
    InsertionSpecies s{0, 1348.0, 0.0012, DiameterDistribution::uniform_diameter, 0.001, 0.00141, 0.0};
    Rng rng(11);
    double sum_mass = 0;
    const int n = 200000;
    for (int k = 0; k < n; ++k) {
        const double d = s.sample_diameter(rng);
        ASSERT_GE(d, 0.001);
        ASSERT_LE(d, 0.00141);
        sum_mass += sphere_mass(d, 1348);
    }
    EXPECT_NEAR(sum_mass / n, s.mean_particle_mass(), 0.005 * s.mean_particle_mass());
}

TEST(Insertion, CrowdedRegionDefersInsteadOfDropping) {
    SystemSettings settings;
    settings.gravity_m_s2 = Vec3::Zero();
    System sys(settings);
    const Material m{2.5e7, 0.25, 1348.0};
    sys.materials.add_type("coarse", m);
    sys.materials.add_type("fines", m);
    auto species = thesis_binary(0.002, 0.001);
    Rng rng(5);
    auto plan = plan_insertion(species, rng);
    const std::size_t planned = plan.size();
    // A region far too small for the whole plan at once.
    const RegionInserter inserter(CylinderRegion{0, 0, 0.006, 0, 0.006}, Vec3::Zero());
    const InsertionEvent ev = inserter.insert(sys, plan, static_cast<int>(planned), species);
    EXPECT_GT(ev.placed, 0);
    EXPECT_GT(ev.deferred, 0);
    EXPECT_EQ(plan.size(), planned - static_cast<std::size_t>(ev.placed));  // deferred ones stay planned
    for (std::size_t i = 0; i < sys.particles.size(); ++i)
        for (std::size_t j = i + 1; j < sys.particles.size(); ++j)
            EXPECT_GE((sys.particles.position[i] - sys.particles.position[j]).norm(),
                      sys.particles.radius[i] + sys.particles.radius[j]);
}
