#include <cmath>
#include <numeric>

#include <gtest/gtest.h>

#include "analysis/segregation.hpp"
#include "data_error_field.hpp"

using namespace granary::analysis;
using granary::analysis::test::data_error_field;

namespace {
DischargeEvents events(std::vector<double> t, std::vector<bool> fines, std::vector<double> mass) {
    return {std::move(t), std::move(fines), std::move(mass)};
}

// Times 0..1 s; fines leave first (all of the first half), coarse afterwards; equal masses.
DischargeEvents fines_first() {
    DischargeEvents e;
    for (int i = 0; i <= 100; ++i) {
        e.time_s.push_back(0.01 * i);
        e.is_fines.push_back(i < 50);
        e.mass_kg.push_back(1e-3);
    }
    return e;
}
}  // namespace

TEST(TrolleySamples, CutsEqualTimeSlicesFromFirstToLastExit) {
    const auto samples = cut_trolley_samples(events({2, 3, 4, 5, 6}, {true, false, true, false, true},
                                                    {1, 1, 1, 1, 1}), 4);
    ASSERT_EQ(samples.size(), 4u);
    EXPECT_DOUBLE_EQ(samples[0].t_start_s, 2.0);
    EXPECT_DOUBLE_EQ(samples[1].t_start_s, 3.0);
    EXPECT_DOUBLE_EQ(samples[3].t_end_s, 6.0);
    EXPECT_DOUBLE_EQ(samples[3].mass_kg, 2.0);   // the last exit stays in the last slice
}

TEST(TrolleySamples, FinesRatioIsRelativeToTheDischargedFinesFraction) {
    const auto samples = cut_trolley_samples(fines_first(), 4);
    ASSERT_EQ(samples.size(), 4u);
    const double phi_f0 = 50.0 / 101.0;
    EXPECT_DOUBLE_EQ(samples[0].fines_fraction, 1.0);
    EXPECT_NEAR(samples[0].fines_ratio, 1.0 / phi_f0, 1e-12);
    EXPECT_DOUBLE_EQ(samples[3].fines_ratio, 0.0);
}

TEST(TrolleySamples, CumulativeMassRatioRisesToOneAndConservesMass) {
    const auto samples = cut_trolley_samples(fines_first());
    ASSERT_EQ(samples.size(), 20u);
    double total = 0.0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
        total += samples[i].mass_kg;
        if (i > 0) {
            EXPECT_GT(samples[i].cumulative_mass_ratio, samples[i - 1].cumulative_mass_ratio);
        }
    }
    EXPECT_NEAR(total, 0.101, 1e-12);
    EXPECT_DOUBLE_EQ(samples.back().cumulative_mass_ratio, 1.0);
}

TEST(TrolleySamples, SkipsEmptySlicesInsteadOfReportingNaN) {
    const auto samples = cut_trolley_samples(events({0, 0.15, 0.95, 1.0}, {true, false, true, false}, {1, 1, 1, 1}), 10);
    ASSERT_EQ(samples.size(), 3u);
    for (const TrolleySample& s : samples) EXPECT_FALSE(std::isnan(s.fines_ratio));
    EXPECT_DOUBLE_EQ(samples[1].cumulative_mass_ratio, 0.5);
    EXPECT_DOUBLE_EQ(samples[1].t_start_s, 0.1);
}

TEST(TrolleySamples, GivenSliceLengthSetsTheSampleCount) {
    EXPECT_EQ(cut_trolley_samples_every(fines_first(), 0.25).size(), 4u);
    EXPECT_EQ(cut_trolley_samples_every(fines_first(), 0.3).size(), 4u);   // last slice runs past 1 s
    // 0.07 / 0.01 is 7.000000000000001 in floating point: still seven slices, not an eighth.
    const auto samples = cut_trolley_samples_every(events({0, 0.035, 0.07}, {true, false, true}, {1, 1, 1}), 0.01);
    EXPECT_NEAR(samples.back().t_end_s, 0.07, 1e-12);
}

TEST(TrolleySamples, DischargeAtOneInstantIsOneSample) {
    const auto samples = cut_trolley_samples(events({1, 1}, {true, false}, {1, 3}));
    ASSERT_EQ(samples.size(), 1u);
    EXPECT_DOUBLE_EQ(samples[0].fines_ratio, 1.0);
    EXPECT_DOUBLE_EQ(samples[0].mass_kg, 4.0);
}

TEST(TrolleySamples, RejectsBadEvents) {
    EXPECT_EQ(data_error_field([] { cut_trolley_samples({}); }), "time_s");
    EXPECT_EQ(data_error_field([] { cut_trolley_samples(events({1, 0}, {true, false}, {1, 1})); }), "time_s[1]");
    EXPECT_EQ(data_error_field([] { cut_trolley_samples(events({0, 1}, {true}, {1, 1})); }), "is_fines");
    EXPECT_EQ(data_error_field([] { cut_trolley_samples(events({0, 1}, {true, false}, {1, 0})); }), "mass_kg[1]");
    EXPECT_EQ(data_error_field([] { cut_trolley_samples(events({0, 1}, {false, false}, {1, 1})); }), "is_fines");
    EXPECT_EQ(data_error_field([] { cut_trolley_samples(fines_first(), 0); }), "sample_count");
    EXPECT_EQ(data_error_field([] { cut_trolley_samples_every(fines_first(), 0.0); }), "slice_s");
}

TEST(FinesRatioCurve, PlotsRatioAgainstCumulativeMass) {
    const auto samples = cut_trolley_samples(fines_first(), 4);
    const Curve curve = fines_ratio_curve(samples);
    ASSERT_EQ(curve.x.size(), samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
        EXPECT_EQ(curve.x[i], samples[i].cumulative_mass_ratio);
        EXPECT_EQ(curve.y[i], samples[i].fines_ratio);
    }
}
