#include <gtest/gtest.h>

#include "analysis/information_criterion.hpp"
#include "data_error_field.hpp"

using namespace granary::analysis;
using granary::analysis::test::data_error_field;

namespace {
ModelScore score(double chi2, std::size_t k, std::size_t n = 10) { return {chi2, n, k, chi2 + 2.0 * k}; }
}  // namespace

TEST(ChiSquare, WeighsResidualsByTheirNoise) {
    EXPECT_DOUBLE_EQ(chi_square(std::vector<double>{1, 2, -3}, std::vector<double>{1, 2, 3}), 3.0);
}

TEST(ScoreModel, AddsTwoPerFittedParameter) {
    const ModelScore s = score_model(std::vector<double>{0.2, -0.4}, std::vector<double>{0.1, 0.2}, 3);
    EXPECT_DOUBLE_EQ(s.chi_square, 8.0);
    EXPECT_DOUBLE_EQ(s.aic, 14.0);
    EXPECT_EQ(s.n_points, 2u);
    EXPECT_EQ(s.n_parameters, 3u);
}

TEST(CompareScores, CallsADropAboveTwoSignificant) {
    EXPECT_TRUE(compare_scores(score(20, 1), score(15.5, 1)).significant);
    const ScoreComparison small = compare_scores(score(20, 1), score(18.5, 1));
    EXPECT_DOUBLE_EQ(small.improvement, 1.5);
    EXPECT_FALSE(small.significant);
}

TEST(CompareScores, ExtraParameterMustPayForItself) {
    // One extra parameter buying a chi-square drop of 3.5 (< 3.84, the 95 % quantile) is not enough.
    const ScoreComparison c = compare_scores(score(20, 1), score(16.5, 2));
    EXPECT_DOUBLE_EQ(c.improvement, 1.5);
    EXPECT_FALSE(c.significant);
    EXPECT_TRUE(compare_scores(score(20, 1), score(15.9, 2)).significant);
}

TEST(CompareScores, WorseCandidateIsNegativeAndNotSignificant) {
    const ScoreComparison c = compare_scores(score(10, 1), score(30, 1));
    EXPECT_LT(c.improvement, 0.0);
    EXPECT_FALSE(c.significant);
}

TEST(InformationCriterion, RejectsBadInput) {
    EXPECT_EQ(data_error_field([] { chi_square(std::vector<double>{1}, std::vector<double>{0}); }), "sigma[0]");
    EXPECT_EQ(data_error_field([] { chi_square(std::vector<double>{1, 2}, std::vector<double>{1}); }), "sigma");
    EXPECT_EQ(data_error_field([] { score_model(std::vector<double>{}, std::vector<double>{}, 1); }), "residuals");
    EXPECT_EQ(data_error_field([] { compare_scores(score(1, 1, 10), score(1, 1, 12)); }), "candidate.n_points");
}
