#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "analysis/correlations.hpp"
#include "data_error_field.hpp"

using namespace granary::analysis;
using granary::analysis::test::data_error_field;

namespace {
constexpr double kOutlet = 0.029, kCoarse = 3.68e-3, kFines = 1.7e-3;
constexpr double kDeg = std::numbers::pi / 180.0;
}  // namespace

TEST(Beverloo, ThesisSiloCoarseOnlyGivesValidationValue) {
    // validation.md §2: porosity 0.4565 -> rho_b = 733 kg/m3 -> about 0.112 kg/s.
    EXPECT_NEAR(beverloo_flow_rate(733.0, kOutlet, kCoarse), 0.112, 0.02 * 0.112);
}

TEST(Beverloo, ScalesWithEffectiveOutletToThePower2Point5) {
    const double w1 = beverloo_flow_rate(733.0, 0.02 + 1.5 * kCoarse, kCoarse);
    const double w2 = beverloo_flow_rate(733.0, 0.04 + 1.5 * kCoarse, kCoarse);
    EXPECT_NEAR(w2 / w1, std::pow(2.0, 2.5), 1e-9);
    EXPECT_NEAR(w1, 0.58 * 733.0 * std::sqrt(9.81) * std::pow(0.02, 2.5), 1e-12);
}

TEST(Beverloo, HopperFactorIsOnlyAppliedWhenPassed) {
    const double flat = beverloo_flow_rate(733.0, kOutlet, kCoarse);
    BeverlooConstants with_hopper;
    with_hopper.hopper_factor = hopper_factor(35 * kDeg);
    EXPECT_NEAR(with_hopper.hopper_factor, std::pow(std::tan(35 * kDeg), -0.35), 1e-12);
    EXPECT_NEAR(beverloo_flow_rate(733.0, kOutlet, kCoarse, with_hopper) / flat, with_hopper.hopper_factor, 1e-12);
}

TEST(HopperFactor, IsOneForSteepHoppers) {
    EXPECT_DOUBLE_EQ(hopper_factor(50 * kDeg), 1.0);
    EXPECT_GT(hopper_factor(44 * kDeg), 1.0);
    EXPECT_EQ(data_error_field([] { hopper_factor(0.0); }), "half_angle_rad");
}

TEST(Beverloo, RejectsOutletNoWiderThanTheEmptyAnnulus) {
    EXPECT_EQ(data_error_field([] { beverloo_flow_rate(733.0, 1.5 * kCoarse, kCoarse); }), "outlet_diameter_m");
    EXPECT_EQ(data_error_field([] { beverloo_flow_rate(-1.0, kOutlet, kCoarse); }), "bulk_density_kg_m3");
}

TEST(MixtureDiameter, IsTheMassWeightedMean) {
    // Mixture A: 10 % fines of 1.7 mm in 3.68 mm coarse.
    EXPECT_NEAR(mass_weighted_mean_diameter(std::vector<double>{kCoarse, kFines}, std::vector<double>{0.9, 0.1}),
                0.9 * kCoarse + 0.1 * kFines, 1e-15);
    EXPECT_NEAR(mass_weighted_mean_diameter(std::vector<double>{kCoarse, kFines}, std::vector<double>{2052, 227}),
                (2052 * kCoarse + 227 * kFines) / 2279, 1e-15);
    EXPECT_EQ(data_error_field([] {
                  mass_weighted_mean_diameter(std::vector<double>{kCoarse, kFines}, std::vector<double>{0, 0});
              }),
              "mass_fractions");
}

TEST(ArteagaTuzun, MatchesTheThesisQuotedLimits) {
    EXPECT_NEAR(arteaga_tuzun_limit(3.0), 0.57, 0.005);
    EXPECT_NEAR(arteaga_tuzun_limit(2.16), 0.65, 0.005);
    EXPECT_EQ(data_error_field([] { arteaga_tuzun_limit(0.5); }), "diameter_ratio");
}
