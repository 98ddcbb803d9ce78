// Materials and type-pair constants: LIGGGHTS's input ranges (with the error naming the value),
// its hard/soft particle overrides, the effective properties, and the Rayleigh time.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "dem/material.hpp"

namespace granary::dem {
namespace {

std::string add_error(MaterialTable& t, const Material& m) {
    try {
        t.add_type("beads", m);
    } catch (const MaterialError& e) {
        return e.what();
    }
    return "";
}

TEST(ContactMaterial, RefusesValuesOutsideLiggghtsRangesNamingTheValue) {
    MaterialTable t;
    EXPECT_NE(add_error(t, {4e6, 0.25, 2500}).find("beads.youngs_modulus_pa"), std::string::npos);
    EXPECT_NE(add_error(t, {2e9, 0.25, 2500}).find("youngs_modulus_pa"), std::string::npos);
    EXPECT_NE(add_error(t, {1e8, 0.55, 2500}).find("beads.poisson_ratio"), std::string::npos);
    EXPECT_NE(add_error(t, {1e8, -0.1, 2500}).find("poisson_ratio"), std::string::npos);
    EXPECT_NE(add_error(t, {1e8, 0.25, 0}).find("density"), std::string::npos);
    EXPECT_EQ(t.type_count(), 0);
    EXPECT_EQ(add_error(t, {5e6, 0.0, 2500}), "");
    EXPECT_EQ(add_error(t, {1e9, 0.5, 2500}), "");
    EXPECT_EQ(add_error(t, {1e20, 0.3, 7800}), "");  // rigid wall
    ASSERT_EQ(t.type_count(), 3);
    for (double e : {0.0, 0.05, 1.01}) {
        try {
            t.set_pair(0, 1, {e, 0.5, 0.0});
            ADD_FAILURE() << "restitution " << e << " accepted";
        } catch (const MaterialError& err) {
            EXPECT_NE(std::string(err.what()).find("beads-beads.restitution"), std::string::npos);
        }
    }
    EXPECT_THROW(t.set_pair(0, 1, {0.5, -0.1, 0.0}), MaterialError);
    EXPECT_THROW(t.set_pair(0, 1, {0.5, 0.1, -0.1}), MaterialError);
    EXPECT_FALSE(t.has_pair(0, 1));
    t.set_pair(0, 1, {1.0, 0.5, 0.0});
    EXPECT_TRUE(t.has_pair(0, 1));
    EXPECT_TRUE(t.has_pair(1, 0));
}

TEST(ContactMaterial, HardAndSoftParticleOverridesLiftTheModulusBounds) {
    MaterialTable t;
    EXPECT_THROW(t.add_type("glass", {4.8e10, 0.2, 2800}), MaterialError);
    t.set_hard_particles(true);
    EXPECT_EQ(t.add_type("glass", {4.8e10, 0.2, 2800}), 0);
    EXPECT_THROW(t.add_type("gel", {1e5, 0.4, 1000}), MaterialError);
    t.set_soft_particles(true);
    EXPECT_EQ(t.add_type("gel", {1e5, 0.4, 1000}), 1);
    EXPECT_THROW(t.add_type("nothing", {0.0, 0.4, 1000}), MaterialError);
}

TEST(ContactMaterial, PairConstantsAreTheEffectivePropertiesAndSymmetric) {
    MaterialTable t;
    const int a = t.add_type("a", {5e7, 0.3, 2500});
    const int b = t.add_type("b", {2e8, 0.2, 7800});
    t.set_pair(a, b, {0.4, 0.35, 0.07});
    const PairConstants& p = t.pair(a, b);
    EXPECT_DOUBLE_EQ(p.youngs_eff, 1.0 / ((1 - 0.09) / 5e7 + (1 - 0.04) / 2e8));
    EXPECT_DOUBLE_EQ(p.shear_eff, 1.0 / (2 * 1.7 * 1.3 / 5e7 + 2 * 1.8 * 1.2 / 2e8));
    const double l = std::log(0.4);
    EXPECT_DOUBLE_EQ(p.beta, l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi));
    EXPECT_EQ(p.sliding_friction, 0.35);
    EXPECT_EQ(p.rolling_friction, 0.07);
    const PairConstants& q = t.pair(b, a);
    EXPECT_EQ(q.youngs_eff, p.youngs_eff);
    EXPECT_EQ(q.beta, p.beta);
    // Adding a type later keeps the pairs already set.
    t.add_type("c", {1e8, 0.25, 1000});
    EXPECT_EQ(t.pair(a, b).youngs_eff, p.youngs_eff);
    EXPECT_TRUE(t.has_pair(a, b));
    EXPECT_FALSE(t.has_pair(a, 2));
}

TEST(ContactMaterial, RigidWallLeavesTheParticleModulusAsTheEffectiveOne) {
    MaterialTable t;
    const int a = t.add_type("a", {5e7, 0.3, 2500});
    const int w = t.add_type("wall", {1e20, 0.3, 7800});
    t.set_pair(a, w, {1.0, 0.0, 0.0});
    EXPECT_NEAR(t.pair(a, w).youngs_eff, 5e7 / (1 - 0.09), 1e-9 * 5e7);
    EXPECT_EQ(t.pair(a, w).beta, 0.0);  // e = 1: no dashpot
}

TEST(ContactMaterial, RayleighTimeMatchesTheThesisFigures) {
    const Material thesis;  // Y = 2.5e7 Pa, nu = 0.25, rho = 1348
    EXPECT_NEAR(rayleigh_time(3.68e-3 / 2, thesis), 7.3e-5, 0.05e-5);  // coarse
    EXPECT_NEAR(rayleigh_time(1.2e-3 / 2, thesis), 2.4e-5, 0.05e-5);   // 1.2 mm fines
}

}  // namespace
}  // namespace granary::dem
