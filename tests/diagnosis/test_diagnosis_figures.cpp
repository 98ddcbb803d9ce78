// The figures a diagnosis report leads with move the way its decision does: the fines-ratio RMSE
// is weighted by sample mass, near-empty samples are listed apart, chi^2 / n is shown.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "diagnosis/held_out.hpp"
#include "diagnosis/report.hpp"
#include "test_diagnosis_support.hpp"

using namespace granary::silo;
using namespace granary::diagnosis;
using granary::diagnosis::test::tiny_case;
namespace analysis = granary::analysis;

namespace {

double lab_curve(double x) { return 1.0 + 0.5 * std::exp(-x / 0.1) - 0.3 * std::sin(M_PI * x) + 0.8 * std::pow(x, 6); }

// The lab's data of one discharge of c's mixture: `samples` trolley samples of equal mass on
// lab_curve + offset, and a flow rate when `flow`.
analysis::MeasuredDataset lab_data(const SiloCase& c, int samples, double offset = 0.0, bool flow = true) {
    analysis::MeasuredCase m;
    m.mixture = "A";
    m.dr = c.diameter_ratio;
    m.fines_fraction = c.fines_fraction;
    analysis::MeasuredSeries fr;
    for (int k = 1; k <= samples; ++k) {
        fr.x.push_back(static_cast<double>(k) / samples);
        fr.y.push_back(lab_curve(fr.x.back()) + offset);
    }
    m.series[analysis::Quantity::FinesRatio] = fr;
    if (flow) m.series[analysis::Quantity::FlowRate] = {{0.0}, {0.017}, {}};
    return {{m}};
}

// A simulated run of c without segregation samples: a flow rate 0.017 kg/s x (1 + flow_noise).
SiloResult bare_run(const SiloCase& c, int replicate, double flow_noise) {
    SiloResult r;
    r.case_name = c.name;
    r.replicate = replicate;
    r.flow.valid = true;
    r.flow.rate_kg_s = 0.017 * (1.0 + flow_noise);
    r.porosity = std::nan("");
    return r;
}

// A simulated run: samples at M/M0 0.1 ... 0.9, 0.997 and a last one of a handful of grains at
// 1.0 (share 0.003), `offset` off the lab curve, the last sample at `last` when given.
SiloResult run(const SiloCase& c, int replicate, double offset, std::mt19937_64& rng, double last = std::nan("")) {
    std::normal_distribution<double> noise(0.0, 0.03);
    SiloResult r = bare_run(c, replicate, 0.01 * noise(rng));
    std::vector<double> xs;
    for (int k = 1; k <= 9; ++k) xs.push_back(k / 10.0);
    xs.push_back(0.997);
    xs.push_back(1.0);
    for (double x : xs) {
        SegregationSample s;
        s.cumulative_mass_ratio = x;
        s.fines_ratio = lab_curve(x) + offset + noise(rng);
        if (x == 1.0 && std::isfinite(last)) s.fines_ratio = last;
        r.segregation.push_back(s);
    }
    return r;
}

}  // namespace

// The defect: a fit closer in the middle and in the rise, whose last, near-empty sample reads
// 3.6 against a measured 1.7. The thesis RMSE over every sample says it got worse; the headline
// figures (mass-weighted RMSE, chi^2 / n) say it got better, as the decision does, and the wild
// sample is listed apart with its residuals.
TEST(DiagnosisFigures, ANearEmptyLastSampleNeitherDominatesTheHeadlineNorVanishes) {
    const SiloCase c = tiny_case("f0.20", 0.2);
    const analysis::MeasuredDataset lab = lab_data(c, 10);   // M/M0 0.1 ... 1.0
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        std::mt19937_64 rng(seed);
        std::vector<SiloResult> baseline_runs, fitted_runs;
        for (int r = 0; r < 3; ++r) baseline_runs.push_back(run(c, r, 0.15, rng));
        for (int r = 0; r < 3; ++r) fitted_runs.push_back(run(c, r, 0.02, rng, 3.6 - 1.7 + lab_curve(1.0)));
        const ModelComparison before = compare_with_measured({c}, baseline_runs, lab);
        CompareOptions o;
        o.spread_from = &before;
        const ModelComparison after = compare_with_measured({c}, fitted_runs, lab, o);
        ASSERT_EQ(before.cases.size(), 1u);
        ASSERT_EQ(after.cases.size(), 1u);
        const CaseGain g = case_gain(before.cases[0], after.cases[0], o.near_empty_fraction);

        ASSERT_TRUE(g.has_fines_ratio);
        EXPECT_GT(g.rmse_after, g.rmse_before) << "seed " << seed << ": the defect, thesis eq. 7.1 over every sample";
        EXPECT_LT(g.weighted_rmse_after, 0.5 * g.weighted_rmse_before) << "seed " << seed;
        EXPECT_LT(g.misfit_after, g.misfit_before) << "seed " << seed;
        EXPECT_EQ(g.weighted_points, 9u);
        ASSERT_EQ(g.near_empty.size(), 1u) << "seed " << seed;
        EXPECT_DOUBLE_EQ(g.near_empty[0].x, 1.0);
        EXPECT_NEAR(g.near_empty[0].mass_share, 0.003, 1e-9);
        EXPECT_NEAR(g.near_empty[0].residual_after, 1.9, 1e-9);

        // The comparison of the fitted model carries the same split.
        const CurveComparison& f = *after.cases[0].fines_ratio;
        ASSERT_EQ(f.mass_share.size(), 10u);
        EXPECT_NEAR(f.mass_share[0], 0.1, 1e-9);
        EXPECT_NEAR(f.mass_share[9], 0.003, 1e-9);
        ASSERT_EQ(f.weighted.near_empty.size(), 1u);
        EXPECT_NEAR(f.weighted.near_empty[0].residual, 1.9, 1e-9);
        EXPECT_LT(after.fines_ratio_weighted_rmse, before.fines_ratio_weighted_rmse);
        EXPECT_EQ(after.fines_ratio_near_empty, 1u);
        EXPECT_LT(after.misfit, before.misfit);

        // The report says so, in JSON and in text.
        DiagnosisReport report;
        report.baseline = before;
        CandidateResult cand;
        cand.name = "fitted";
        cand.evaluated = true;
        cand.gains = {g};
        report.candidates = {cand};
        report.options = nlohmann::json::object();
        const nlohmann::json j = to_json(report);
        const nlohmann::json& jg = j["candidates"][0]["gains"][0];
        EXPECT_LT(jg["fines_ratio"]["weighted_rmse_after"].get<double>(), jg["fines_ratio"]["weighted_rmse_before"].get<double>());
        EXPECT_EQ(jg["fines_ratio"]["near_empty"].size(), 1u);
        EXPECT_LT(jg["misfit_after"].get<double>(), jg["misfit_before"].get<double>());
        const std::string text = to_text(report);
        EXPECT_NE(text.find("near-empty samples, apart: [M/M0 1.000"), std::string::npos) << text;
        EXPECT_NE(text.find("RMSE by sample mass"), std::string::npos) << text;
        EXPECT_NE(to_text(after).find("near-empty samples, apart from the RMSE"), std::string::npos) << to_text(after);
    }
}

TEST(DiagnosisFigures, MassSharesFollowTheInterpolationAndSizesMustAgree) {
    // Two samples of a run, at 0.6 and 1.0: a measured point at 0.8 reads both, half each.
    CurveComparison c;
    c.x = {0.3, 0.8, 1.0};
    c.measured = {1.0, 1.0, 1.0};
    c.simulated_mean = {1.1, 1.2, 1.3};
    c.residual = {0.1, 0.2, 0.3};
    const MassWeightedError e = mass_weighted_error(c, {0.6, 0.5, 0.4}, 0.5);
    EXPECT_NEAR(e.median_share, 0.5, 1e-12);
    EXPECT_EQ(e.n_points, 3u);
    EXPECT_NEAR(e.rmse, std::sqrt((0.6 * 0.01 + 0.5 * 0.04 + 0.4 * 0.09) / 1.5), 1e-12);
    const MassWeightedError apart = mass_weighted_error(c, {0.6, 0.5, 0.1}, 0.5);
    EXPECT_EQ(apart.n_points, 2u);
    ASSERT_EQ(apart.near_empty.size(), 1u);
    EXPECT_DOUBLE_EQ(apart.near_empty[0].residual, 0.3);
    EXPECT_THROW(mass_weighted_error(c, {0.5, 0.5}, 0.5), std::invalid_argument);

    const SiloCase sc = tiny_case("f0.20", 0.2);
    SiloResult r;
    r.case_name = sc.name;
    r.flow.valid = false;
    r.porosity = std::nan("");
    for (double x : {0.6, 1.0}) r.segregation.push_back({0.0, 0.2, 1.0, x});
    analysis::MeasuredCase m;
    m.mixture = "A";
    m.dr = sc.diameter_ratio;
    m.fines_fraction = sc.fines_fraction;
    m.series[analysis::Quantity::FinesRatio] = {{0.3, 0.8, 1.0}, {1.0, 1.0, 1.0}, {}};
    const ModelComparison mc = compare_with_measured({sc}, {r}, {{m}});
    const CurveComparison& f = *mc.cases[0].fines_ratio;
    ASSERT_EQ(f.mass_share.size(), 3u);
    EXPECT_NEAR(f.mass_share[0], 0.6, 1e-12);   // before the first sample: the first sample's share
    EXPECT_NEAR(f.mass_share[1], 0.5, 1e-12);   // half 0.6, half 0.4
    EXPECT_NEAR(f.mass_share[2], 0.4, 1e-12);
}

namespace {

// Runs whose samples carry AR(1) noise along M/M0 with lag-1 correlation `rho`.
std::vector<SiloResult> correlated_runs(const SiloCase& c, int runs, double rho, std::mt19937_64& rng) {
    std::normal_distribution<double> n01(0.0, 1.0);
    std::vector<SiloResult> out;
    for (int r = 0; r < runs; ++r) {
        SiloResult res = bare_run(c, r, 0.02 * n01(rng));
        double e = n01(rng);
        for (int k = 1; k <= 20; ++k) {
            e = rho * e + std::sqrt(1.0 - rho * rho) * n01(rng);
            res.segregation.push_back({0.0, 0.0, lab_curve(k / 20.0) + 0.05 * e, k / 20.0});
        }
        out.push_back(res);
    }
    return out;
}

}  // namespace

// The lag-1 autocorrelation of a run's samples about the others' mean follows the truth over
// draws, and with count_correlated_samples the fines-ratio chi^2 and its threshold count n_eff.
TEST(DiagnosisFigures, CorrelatedNeighbouringSamplesCountAsFewerIndependentOnes) {
    const SiloCase c = tiny_case("f0.20", 0.2);
    const analysis::MeasuredDataset lab = lab_data(c, 20, 0.1, false);   // off by 2 sample sigmas
    double independent = 0.0, correlated = 0.0;
    const int draws = 8;
    for (int seed = 1; seed <= draws; ++seed) {
        std::mt19937_64 rng(seed);
        const ModelComparison plain = compare_with_measured({c}, correlated_runs(c, 4, 0.0, rng), lab);
        independent += plain.cases[0].fines_ratio->residual_autocorrelation / draws;
        const std::vector<SiloResult> runs = correlated_runs(c, 4, 0.7, rng);
        const ModelComparison off = compare_with_measured({c}, runs, lab);
        correlated += off.cases[0].fines_ratio->residual_autocorrelation / draws;
        CompareOptions o;
        o.count_correlated_samples = true;
        const ModelComparison on = compare_with_measured({c}, runs, lab, o);
        const CurveComparison& f_off = *off.cases[0].fines_ratio;
        const CurveComparison& f_on = *on.cases[0].fines_ratio;
        EXPECT_EQ(f_off.evidence_fraction, 1.0);
        EXPECT_DOUBLE_EQ(f_on.evidence_fraction, evidence_fraction(f_off.residual_autocorrelation));
        EXPECT_NEAR(f_on.chi_square, f_on.evidence_fraction * f_off.chi_square, 1e-9 * f_off.chi_square);
        EXPECT_LT(f_on.chi_square_threshold, f_off.chi_square_threshold);
        EXPECT_NEAR(on.effective_points, f_on.evidence_fraction * 20.0, 1e-9);   // no flow rate measured
        EXPECT_EQ(on.n_points, off.n_points);
    }
    EXPECT_LT(std::abs(independent), 0.2) << "independent samples";
    EXPECT_GT(correlated, 0.4) << "samples with lag-1 correlation 0.7";
    std::printf("mean estimated rho: %.3f (independent), %.3f (0.7)\n", independent, correlated);
    EXPECT_DOUBLE_EQ(evidence_fraction(-0.3), 1.0);
    EXPECT_DOUBLE_EQ(evidence_fraction(0.95), 0.1 / 1.9);
}
