#include <cmath>

#include <gtest/gtest.h>

#include "analysis/metrics.hpp"
#include "data_error_field.hpp"

using namespace granary::analysis;
using granary::analysis::test::data_error_field;

TEST(Interpolate, IsLinearBetweenPointsAndClampedOutside) {
    const Curve c{{0, 1, 3}, {0, 2, 0}};
    EXPECT_DOUBLE_EQ(interpolate(c, 0.5), 1.0);
    EXPECT_DOUBLE_EQ(interpolate(c, 1.0), 2.0);
    EXPECT_DOUBLE_EQ(interpolate(c, 2.5), 0.5);
    EXPECT_DOUBLE_EQ(interpolate(c, -4.0), 0.0);
    EXPECT_DOUBLE_EQ(interpolate(c, 9.0), 0.0);
    EXPECT_EQ(interpolate(c, std::vector<double>{0.5, 2.0}), (std::vector<double>{1.0, 1.0}));
}

TEST(Interpolate, RejectsCurvesWithoutIncreasingX) {
    EXPECT_EQ(data_error_field([] { interpolate(Curve{{0, 1, 1}, {0, 1, 2}}, 0.5); }), "curve.x[2]");
    EXPECT_EQ(data_error_field([] { interpolate(Curve{{}, {}}, 0.5); }), "curve.x");
    EXPECT_EQ(data_error_field([] { interpolate(Curve{{0, 1}, {0}}, 0.5); }), "curve.y");
}

TEST(CurveError, FollowsThesisEquations71And72) {
    // Simulated y = 1 + x; measured points off by +-0.25; mean measured 1.5.
    const CurveError e = curve_error(Curve{{0, 1}, {1, 2}}, Curve{{0.25, 0.75}, {1.0, 2.0}});
    EXPECT_EQ(e.n_points, 2u);
    EXPECT_DOUBLE_EQ(e.rmse, 0.25);
    EXPECT_DOUBLE_EQ(e.nrmse, 0.25 / 1.5);
}

TEST(CurveError, IsZeroWhenMeasuredPointsLieOnTheSimulatedCurve) {
    const CurveError e = curve_error(Curve{{0, 0.5, 1}, {1.4, 0.8, 1.2}}, Curve{{0.25, 0.5, 1}, {1.1, 0.8, 1.2}});
    EXPECT_NEAR(e.rmse, 0.0, 1e-15);
}

TEST(CurveError, RejectsZeroMeanMeasurement) {
    EXPECT_EQ(data_error_field([] { curve_error(Curve{{0, 1}, {1, 1}}, Curve{{0, 1}, {-1, 1}}); }), "measured.y");
}

TEST(Residuals, AreSimulatedMinusMeasured) {
    EXPECT_EQ(residuals(Curve{{0, 1}, {1, 1}}, Curve{{0.5}, {1.5}}), std::vector<double>{-0.5});
}

namespace {
// Measured: an early peak, a middle dip, a late rise. Simulated: flatter, with a later final peak.
const Curve kMeasured{{0.1, 0.2, 0.5, 0.8, 0.9, 1.0}, {1.6, 1.2, 0.7, 0.9, 1.5, 1.1}};
const Curve kSimulated{{0.1, 0.2, 0.5, 0.8, 0.9, 1.0}, {1.2, 1.0, 0.9, 0.9, 1.3, 1.8}};
}  // namespace

TEST(ResidualByRegion, SplitsAtSampleEndsAndFindsEachRegionsFeature) {
    const RegionResiduals r = residual_by_region(kSimulated, kMeasured, std::vector<double>(6, 0.01));
    EXPECT_EQ(r.early_excess.n_points, 2u);          // x = 0.2 closes the early region
    EXPECT_NEAR(r.early_excess.mean_residual, -0.3, 1e-12);
    EXPECT_DOUBLE_EQ(r.early_excess.measured_extreme, 1.6);
    EXPECT_DOUBLE_EQ(r.early_excess.measured_extreme_x, 0.1);
    EXPECT_EQ(r.middle_retention.n_points, 2u);      // x = 0.8 closes the middle region
    EXPECT_DOUBLE_EQ(r.middle_retention.measured_extreme, 0.7);
    EXPECT_DOUBLE_EQ(r.middle_retention.simulated_extreme, 0.9);
    EXPECT_EQ(r.final_rise.n_points, 2u);
    EXPECT_DOUBLE_EQ(r.final_rise.simulated_extreme, 1.8);   // later and higher than measured
    EXPECT_DOUBLE_EQ(r.final_rise.simulated_extreme_x, 1.0);
    EXPECT_DOUBLE_EQ(r.final_rise.measured_extreme_x, 0.9);
}

TEST(ResidualByRegion, ResidualWithinReplicateNoiseIsNotSignificant) {
    // Early region: mean residual -0.3 over 2 points; threshold = 2 * sigma / sqrt(2).
    const RegionResiduals quiet = residual_by_region(kSimulated, kMeasured, std::vector<double>(6, 0.1));
    EXPECT_NEAR(quiet.early_excess.noise_threshold, 2 * 0.1 / std::sqrt(2.0), 1e-12);
    EXPECT_TRUE(quiet.early_excess.significant);
    const RegionResiduals noisy = residual_by_region(kSimulated, kMeasured, std::vector<double>(6, 0.3));
    EXPECT_FALSE(noisy.early_excess.significant);
}

TEST(ResidualByRegion, RegionWithoutMeasuredPointsHasNoVerdict) {
    const Curve measured{{0.5, 0.6}, {0.8, 0.9}};
    const RegionResiduals r = residual_by_region(kSimulated, measured, std::vector<double>{0.0, 0.0});
    EXPECT_EQ(r.early_excess.n_points, 0u);
    EXPECT_TRUE(std::isnan(r.early_excess.mean_residual));
    EXPECT_TRUE(std::isnan(r.early_excess.measured_extreme));
    EXPECT_FALSE(r.early_excess.significant);
    EXPECT_DOUBLE_EQ(r.early_excess.simulated_extreme, 1.2);
}

TEST(ResidualByRegion, RejectsMismatchedOrNegativeSpread) {
    EXPECT_EQ(data_error_field([] { residual_by_region(kSimulated, kMeasured, std::vector<double>(5, 0.1)); }),
              "replicate_std");
    EXPECT_EQ(data_error_field([] { residual_by_region(kSimulated, kMeasured, std::vector<double>(6, -0.1)); }),
              "replicate_std");
}
