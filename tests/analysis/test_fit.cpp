#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "analysis/fit.hpp"
#include "data_error_field.hpp"

using namespace granary::analysis;
using granary::analysis::test::data_error_field;

TEST(FitLine, RecoversAnExactLine) {
    const std::vector<double> x = {0, 1, 2, 3, 4}, y = {2, 5, 8, 11, 14};
    const LineFit fit = fit_line(x, y);
    EXPECT_NEAR(fit.intercept, 2.0, 1e-12);
    EXPECT_NEAR(fit.slope, 3.0, 1e-12);
    EXPECT_NEAR(fit.slope_std_error, 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(fit.r_squared, 1.0);
}

TEST(FitLine, SlopeUncertaintyAndRSquaredMatchHandComputation) {
    // Sxx = 5, Sxy = 4.5, Syy = 4.75, SSR = 0.7 -> slope 0.9, se = sqrt(0.7 / 2 / 5).
    const LineFit fit = fit_line(std::vector<double>{0, 1, 2, 3}, std::vector<double>{0, 1, 1, 3});
    EXPECT_NEAR(fit.slope, 0.9, 1e-12);
    EXPECT_NEAR(fit.intercept, -0.1, 1e-12);
    EXPECT_NEAR(fit.slope_std_error, std::sqrt(0.07), 1e-12);
    EXPECT_NEAR(fit.r_squared, 1.0 - 0.7 / 4.75, 1e-12);
}

TEST(FitLine, TwoPointsHaveAnUndefinedSlopeUncertainty) {
    const LineFit fit = fit_line(std::vector<double>{0, 1}, std::vector<double>{1, 3});
    EXPECT_DOUBLE_EQ(fit.slope, 2.0);
    EXPECT_TRUE(std::isnan(fit.slope_std_error));
}

TEST(FitLine, StaysAccurateFarFromTheOrigin) {
    std::vector<double> x, y;
    for (int i = 0; i < 100; ++i) {
        x.push_back(1e6 + 0.01 * i);
        y.push_back(5.0 + 0.1 * 0.01 * i);
    }
    EXPECT_NEAR(fit_line(x, y).slope, 0.1, 1e-8);
}

TEST(FitLine, RejectsBadInput) {
    EXPECT_EQ(data_error_field([] { fit_line(std::vector<double>{1, 1, 1}, std::vector<double>{1, 2, 3}); }), "x");
    EXPECT_EQ(data_error_field([] { fit_line(std::vector<double>{1, 2}, std::vector<double>{1}); }), "y");
    EXPECT_EQ(data_error_field([] { fit_line(std::vector<double>{1, 2}, std::vector<double>{1, NAN}); }), "y[1]");
}

namespace {
// 0.1 kg/s from t = 1 s until 0.45 kg, then a slow 0.01 kg/s tail to 0.5 kg; sampled every 0.01 s.
void discharge_with_startup_and_tail(std::vector<double>& t, std::vector<double>& m) {
    for (int i = 0; i <= 1050; ++i) {
        const double time = 0.01 * i;
        t.push_back(time);
        m.push_back(time < 1.0 ? 0.0 : time < 5.5 ? 0.1 * (time - 1.0) : 0.45 + 0.01 * (time - 5.5));
    }
}
}  // namespace

TEST(FitFlowRate, FitsOnlyTheSteadyWindow) {
    std::vector<double> t, m;
    discharge_with_startup_and_tail(t, m);
    const FlowRateFit fit = fit_flow_rate(t, m);   // window 0.1 .. 0.4 kg: inside the steady part
    ASSERT_TRUE(fit.valid);
    EXPECT_NEAR(fit.line.slope, 0.1, 1e-9);
    EXPECT_NEAR(fit.t_start_s, 2.0, 0.011);
    EXPECT_NEAR(fit.t_end_s, 5.0, 0.011);
    EXPECT_GE(fit.n_points, 299u);
    EXPECT_LE(fit.n_points, 301u);
    EXPECT_LT(fit_line(t, m).slope, 0.07);          // the whole curve would understate the rate
}

TEST(FitFlowRate, CustomFractionsMoveTheWindow) {
    std::vector<double> t, m;
    discharge_with_startup_and_tail(t, m);
    const FlowRateFit fit = fit_flow_rate(t, m, 0.5, 0.6);   // 0.25 .. 0.30 kg
    EXPECT_NEAR(fit.t_start_s, 3.5, 0.011);
    EXPECT_NEAR(fit.t_end_s, 4.0, 0.011);
}

TEST(FitFlowRate, InvalidWithFewerThanThreePointsInTheWindow) {
    const FlowRateFit fit =
        fit_flow_rate(std::vector<double>{0, 1, 2, 3}, std::vector<double>{0, 0.5, 0.9, 1.0});
    EXPECT_FALSE(fit.valid);
    EXPECT_EQ(fit.n_points, 1u);
    EXPECT_DOUBLE_EQ(fit.t_start_s, 1.0);
}

TEST(FitFlowRate, InvalidWhenNothingWasDischarged) {
    EXPECT_FALSE(fit_flow_rate(std::vector<double>{0, 1, 2, 3}, std::vector<double>{0, 0, 0, 0}).valid);
    EXPECT_FALSE(fit_flow_rate(std::vector<double>{}, std::vector<double>{}).valid);
}

TEST(FitFlowRate, RejectsBadInput) {
    const std::vector<double> m = {0, 1, 2};
    EXPECT_EQ(data_error_field([&] { fit_flow_rate(std::vector<double>{0, 1, 1}, m); }), "times_s[2]");
    EXPECT_EQ(data_error_field([&] { fit_flow_rate(std::vector<double>{0, 1, 2}, m, 0.8, 0.2); }), "low_fraction");
    EXPECT_EQ(data_error_field([&] { fit_flow_rate(std::vector<double>{0, 1}, m); }), "cumulative_mass_kg");
}

TEST(ReplicateStats, GivesMeanSampleStdAndStandardError) {
    const ReplicateStats s = replicate_stats(std::vector<double>{2, 4, 4, 4, 5, 5, 7, 9});
    EXPECT_EQ(s.n, 8u);
    EXPECT_DOUBLE_EQ(s.mean, 5.0);
    EXPECT_NEAR(s.std_dev, std::sqrt(32.0 / 7.0), 1e-12);
    EXPECT_NEAR(s.std_error, std::sqrt(32.0 / 7.0) / std::sqrt(8.0), 1e-12);
}

TEST(ReplicateStats, OneReplicateHasUndefinedSpread) {
    const ReplicateStats s = replicate_stats(std::vector<double>{0.11});
    EXPECT_DOUBLE_EQ(s.mean, 0.11);
    EXPECT_TRUE(std::isnan(s.std_dev));
    EXPECT_TRUE(std::isnan(s.std_error));
}

TEST(ReplicateStats, RejectsEmptyAndNonFinite) {
    EXPECT_EQ(data_error_field([] { replicate_stats(std::vector<double>{}); }), "values");
    EXPECT_EQ(data_error_field([] { replicate_stats(std::vector<double>{1, INFINITY}); }), "values[1]");
}
