#include <gtest/gtest.h>

#include <cmath>

#include "analysis/estimated_spread.hpp"

using namespace granary::analysis;

TEST(EstimatedSpread, ChiSquareQuantileIsCloseToTheTables) {
    // chi^2 quantiles at p = 1 % (z = 2.326): 6.63 (1), 23.21 (10), 63.69 (40).
    EXPECT_NEAR(chi_square_quantile(10, 2.326), 23.21, 0.1);
    EXPECT_NEAR(chi_square_quantile(40, 2.326), 63.69, 0.1);
    EXPECT_EQ(chi_square_quantile(0, 2.326), 0.0);
    EXPECT_NEAR(chi_square_quantile(10, 0.0), 10.0 * std::pow(1.0 - 2.0 / 90.0, 3), 1e-12);
}

TEST(EstimatedSpread, ScaledQuantileIsPlainChiSquareAtTheChiSquareVariance) {
    EXPECT_DOUBLE_EQ(scaled_chi_square_quantile(10, 20, 2.326), chi_square_quantile(10, 2.326));
    EXPECT_DOUBLE_EQ(scaled_chi_square_quantile(10, 0, 2.326), chi_square_quantile(10, 2.326));
    EXPECT_GT(scaled_chi_square_quantile(10, 40, 2.326), chi_square_quantile(10, 2.326)) << "heavier tails, higher threshold";
}

TEST(EstimatedSpread, RobustSquareCapsAtKSquared) {
    EXPECT_DOUBLE_EQ(robust_square(2.0, 3.0), 4.0);
    EXPECT_DOUBLE_EQ(robust_square(-5.0, 3.0), 9.0);
    EXPECT_DOUBLE_EQ(robust_square(5.0, 0.0), 25.0);
}

TEST(EstimatedSpread, DegreesOfFreedomAndTheirCorrections) {
    EXPECT_DOUBLE_EQ(combined_dof(4, 12), 4.0 / (1.0 / 4 + 1.0 / 12));
    EXPECT_DOUBLE_EQ(combined_dof(0, 12), 12.0);
    EXPECT_DOUBLE_EQ(combined_dof(4, 0), 4.0);
    EXPECT_DOUBLE_EQ(spread_mean_inflation(6), 1.5);
    EXPECT_DOUBLE_EQ(spread_mean_inflation(1), 3.0) << "nu below 3 taken as 3";
    EXPECT_DOUBLE_EQ(spread_variance_factor(7), 2.0);
    EXPECT_DOUBLE_EQ(spread_difference_factor(6), 2.0);
    EXPECT_NEAR(spread_mean_inflation(INFINITY), 1.0, 1e-8) << "a known variance needs no correction";
    EXPECT_NEAR(spread_variance_factor(INFINITY), 1.0, 1e-8);
}
