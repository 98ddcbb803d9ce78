// Fast tests of the diagnosis: candidate effects, probes, the comparison with measured data and
// the decision logic, with a synthetic engine in place of the DEM (no simulation).
#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "analysis/metrics.hpp"
#include "diagnosis/candidate_effects.hpp"
#include "diagnosis/report.hpp"
#include "diagnosis/sequential.hpp"
#include "diagnosis_power_tally.hpp"
#include "silo/case_json.hpp"
#include "silo/study.hpp"
#include "test_diagnosis_support.hpp"

using namespace granary::silo;
using namespace granary::diagnosis;
using granary::diagnosis::test::measured_from_runs;
using granary::diagnosis::test::SyntheticEngine;
using granary::diagnosis::test::tiny_case;
using granary::diagnosis::test::two_cases;
namespace analysis = granary::analysis;

namespace {

// "Measured" data: one synthetic run per case, seeds the diagnosis does not use.
analysis::MeasuredDataset synthetic_measured(const std::vector<SiloCase>& truth, const SyntheticEngine& engine,
                                             std::uint64_t seed = 900) {
    return granary::diagnosis::test::measured_one_run_each(truth, engine.runner(), seed);
}

DiagnosisReport diagnose_synthetic(const std::vector<SiloCase>& truth, DiagnosisOptions options = {},
                                   std::uint64_t seed = 900) {
    const SyntheticEngine engine;
    return diagnose(two_cases(), synthetic_measured(truth, engine, seed), options, engine.runner());
}

const CandidateResult& candidate(const DiagnosisReport& r, const std::string& name) {
    for (const CandidateResult& c : r.candidates)
        if (c.name == name) return c;
    throw std::runtime_error("no candidate " + name);
}

}  // namespace

// ---------------------------------------------------------------- candidate effects

TEST(CandidateEffects, RegistryHasTheFiveCandidatesAllAvailable) {
    const auto& r = default_candidates();
    std::vector<std::string> names;
    for (const CandidateEffect& e : r) names.push_back(e.name);
    EXPECT_EQ(names, (std::vector<std::string>{"particle_shape", "size_spread", "lab_filling", "hopper_roughness", "pair_rolling"}));
    for (const CandidateEffect& e : r) {
        EXPECT_TRUE(e.available) << e.name;
        EXPECT_GE(e.parameters.size(), 1u);
        EXPECT_LE(e.parameters.size(), 2u);
        for (const ParameterSpec& p : e.parameters) EXPECT_LT(p.min, p.max) << e.name;
    }
    EXPECT_EQ(find_candidate("no_such"), nullptr);
}

TEST(CandidateEffects, BaselineValuesReproduceTheBaseCase) {
    const SiloCase base = tiny_case("a", 0.3);
    for (const char* name : {"particle_shape", "size_spread", "hopper_roughness", "pair_rolling"}) {
        const CandidateEffect& e = *find_candidate(name);
        const auto values = e.baseline_values(base);
        ASSERT_TRUE(values) << name;
        EXPECT_EQ(case_to_json(e.apply(base, *values)), case_to_json(base)) << name;
    }
    EXPECT_FALSE(find_candidate("lab_filling")->baseline_values(base)) << "a stream fill is not in the batch family";
}

TEST(CandidateEffects, EachSetsItsOwnFields) {
    const SiloCase base = tiny_case("a", 0.3);
    const SiloCase s = find_candidate("size_spread")->apply(base, {0.15});
    for (const SpeciesSpec& sp : s.species) {
        EXPECT_EQ(sp.distribution, SizeDistribution::uniform_diameter);
        EXPECT_NEAR(sp.diameter_min_m, 0.85 * sp.diameter_m, 1e-15);
        EXPECT_NEAR(sp.diameter_max_m, 1.15 * sp.diameter_m, 1e-15);
    }
    const SiloCase f = find_candidate("lab_filling")->apply(base, {0.3});
    EXPECT_EQ(f.filling.protocol, FillingProtocol::batches);
    EXPECT_NEAR(f.filling.region_radius_m, 0.3 * 0.0225, 1e-15);
    EXPECT_EQ(f.filling.batch_count, base.filling.batch_count);
    EXPECT_DOUBLE_EQ(f.run.max_fill_time_s, base.run.max_fill_time_s + base.filling.batch_count * base.run.max_settle_time_s)
        << "each batch may settle for run.max_settle_time_s";
    const SiloCase narrow = find_candidate("lab_filling")->apply(base, {0.1});
    EXPECT_GE(narrow.filling.region_radius_m, 0.75 * 0.0025) << "the pour region still holds a coarse grain";
    const SiloCase h = find_candidate("hopper_roughness")->apply(base, {0.8, 2.0});
    EXPECT_DOUBLE_EQ(h.contact.coarse_hopper.sliding_friction, 0.8);
    EXPECT_DOUBLE_EQ(h.contact.fines_hopper.sliding_friction, 0.8);
    EXPECT_DOUBLE_EQ(h.contact.coarse_hopper.rolling_friction, 2.0 * base.contact.coarse_hopper.rolling_friction);
    EXPECT_DOUBLE_EQ(h.contact.fines_hopper.rolling_friction, 2.0 * base.contact.fines_hopper.rolling_friction);
    EXPECT_EQ(case_to_json(h)["contact"]["coarse_bin"], case_to_json(base)["contact"]["coarse_bin"]) << "the bin is untouched";
    const SiloCase shape = find_candidate("particle_shape")->apply(base, {1.6, 1.0});
    EXPECT_DOUBLE_EQ(shape.species[0].aspect_ratio, 1.6);
    EXPECT_EQ(shape.species[0].clump_spheres, 3);
    EXPECT_DOUBLE_EQ(shape.species[1].aspect_ratio, 1.0) << "fines stay spheres";
    const SiloCase dimers = [&] {
        SiloCase t = base;
        t.species[1].aspect_ratio = 1.5;
        t.species[1].clump_spheres = 2;
        return t;
    }();
    EXPECT_FALSE(find_candidate("particle_shape")->baseline_values(dimers)) << "dimers are not in the family of rows of three";
    const SiloCase p = find_candidate("pair_rolling")->apply(base, {1.2});
    EXPECT_DOUBLE_EQ(p.contact.coarse_fines.rolling_friction, 1.2);
    EXPECT_DOUBLE_EQ(p.contact.fines_fines.rolling_friction, base.contact.fines_fines.rolling_friction);
}

TEST(CandidateEffects, ApplyRefusesValuesOutsideTheRange) {
    const SiloCase base = tiny_case("a", 0.3);
    EXPECT_THROW(find_candidate("size_spread")->apply(base, {0.3}), std::invalid_argument);
    EXPECT_THROW(find_candidate("size_spread")->apply(base, {-0.01}), std::invalid_argument);
    EXPECT_THROW(find_candidate("hopper_roughness")->apply(base, {0.5}), std::invalid_argument) << "two parameters";
    EXPECT_THROW(find_candidate("pair_rolling")->apply(base, {std::nan("")}), std::invalid_argument);
    EXPECT_THROW(find_candidate("particle_shape")->apply(base, {3.2, 1.0}), std::invalid_argument) << "rows of three end at 3";
}

TEST(CandidateEffects, ProbeValues) {
    const ParameterSpec p{"x", "", "", 0.0, 1.0};
    EXPECT_EQ(probe_values(p, 0.0, true, 2), (std::vector<double>{0.5, 1.0}));
    EXPECT_EQ(probe_values(p, 1.0, true, 2), (std::vector<double>{0.0, 0.5}));
    EXPECT_EQ(probe_values(p, 0.5, true, 2), (std::vector<double>{0.0, 1.0}));
    const auto free3 = probe_values(p, 0.5, false, 3);
    ASSERT_EQ(free3.size(), 3u);
    EXPECT_NEAR(free3[0], 1.0 / 6, 1e-12);
    EXPECT_NEAR(free3[1], 0.5, 1e-12);
    EXPECT_NEAR(free3[2], 5.0 / 6, 1e-12);
    EXPECT_EQ(probe_values(p, 0.5, false, 1), (std::vector<double>{0.5}));
    EXPECT_EQ(probe_values(p, 0.5, false, 2), (std::vector<double>{0.25, 0.75}));
    const auto q = probe_values({"s", "", "", 0.2, 1.0}, 0.4, true, 2);
    ASSERT_EQ(q.size(), 2u);
    EXPECT_NEAR(q[0], 0.7, 1e-12);
    EXPECT_NEAR(q[1], 1.0, 1e-12);
    for (double v : probe_values(p, 0.3, true, 4)) EXPECT_NE(v, 0.3);
    EXPECT_THROW(probe_values(p, 0.5, true, 0), std::invalid_argument);
}

// ---------------------------------------------------------------- compare_with_measured

TEST(CompareWithMeasured, ErrorsAreThesisEquationsAndNoiseIsNotCalledAnError) {
    const SyntheticEngine engine;
    const std::vector<SiloCase> cases = two_cases();
    const analysis::MeasuredDataset measured = synthetic_measured(cases, engine);
    std::vector<SiloResult> results;
    for (const SiloCase& c : cases)
        for (int r = 0; r < 4; ++r) {
            SiloCase x = c;
            x.run.seed = 1 + r;
            results.push_back(engine(x));
        }
    const ModelComparison mc = compare_with_measured(cases, results, measured);
    ASSERT_EQ(mc.cases.size(), 2u);
    for (const CaseComparison& cc : mc.cases) {
        ASSERT_TRUE(cc.fines_ratio);
        const CurveComparison& f = *cc.fines_ratio;
        const analysis::MeasuredSeries& m = *analysis::match_case(measured, cc.diameter_ratio, cc.fines_fraction)->find(analysis::Quantity::FinesRatio);
        const analysis::CurveError e = analysis::curve_error(analysis::Curve{m.x, f.simulated_mean}, analysis::Curve{m.x, m.y});
        EXPECT_DOUBLE_EQ(f.error.rmse, e.rmse);
        EXPECT_DOUBLE_EQ(f.error.nrmse, e.nrmse);
        double mean_y = 0;
        for (double y : m.y) mean_y += y / m.y.size();
        EXPECT_NEAR(f.error.nrmse, f.error.rmse / mean_y, 1e-12);
        EXPECT_EQ(cc.replicates, 4);
        EXPECT_TRUE(cc.flow_rate.present);
        EXPECT_TRUE(cc.regions);
        for (double s : f.replicate_std) EXPECT_GT(s, 0.0);
    }
    EXPECT_FALSE(mc.discrepancy_significant) << to_text(mc);

    // The same data against a model with a rough hopper: flow rate and final rise are off.
    std::vector<SiloCase> rough;
    std::vector<SiloResult> rough_results;
    for (const SiloCase& c : cases) rough.push_back(find_candidate("hopper_roughness")->apply(c, {0.9, 1.0}));
    for (const SiloCase& c : rough)
        for (int r = 0; r < 3; ++r) {
            SiloCase x = c;
            x.run.seed = 1 + r;
            rough_results.push_back(engine(x));
        }
    CompareOptions o;
    o.spread_from = &mc;
    const ModelComparison bad = compare_with_measured(rough, rough_results, measured, o);
    EXPECT_TRUE(bad.discrepancy_significant) << to_text(bad);
    for (const CaseComparison& cc : bad.cases) {
        EXPECT_TRUE(cc.flow_rate.significant);
        EXPECT_LT(cc.flow_rate.relative_error, -0.2);
        ASSERT_TRUE(cc.regions);
        EXPECT_TRUE(cc.regions->final_rise.significant);
        EXPECT_GT(cc.regions->final_rise.mean_residual, 0.0);
    }
    const std::string svg = svg_fines_ratio(mc.cases[0], &bad.cases[0], "rough");
    EXPECT_EQ(svg.rfind("<svg", 0), 0u);
    EXPECT_NE(svg_residuals(mc.cases[0]).find("</svg>"), std::string::npos);
    EXPECT_NE(svg_flow_rate(mc, &bad).find("</svg>"), std::string::npos);
    const nlohmann::json j = to_json(bad);
    EXPECT_TRUE(j["overall"]["discrepancy_significant"].get<bool>());
    EXPECT_EQ(j["cases"].size(), 2u);
}

TEST(CompareWithMeasured, UnmatchedAndUnknownCases) {
    const SyntheticEngine engine;
    const std::vector<SiloCase> cases = two_cases();
    const analysis::MeasuredDataset measured = synthetic_measured({cases[0]}, engine);
    std::vector<SiloResult> results{engine(cases[0]), engine(cases[1])};
    const ModelComparison mc = compare_with_measured(cases, results, measured);
    EXPECT_EQ(mc.cases.size(), 1u);
    EXPECT_EQ(mc.unmatched_cases, std::vector<std::string>{"f0.40"});
    SiloResult stray = engine(cases[0]);
    stray.case_name = "nope";
    EXPECT_THROW(compare_with_measured(cases, {stray}, measured), std::invalid_argument);
    EXPECT_THROW(compare_with_measured({cases[1]}, {}, measured), std::invalid_argument);
}

TEST(CompareWithMeasured, FlowRateFromTheDischargedMassCurveWhenNoFlowRows) {
    const SyntheticEngine engine;
    SiloCase c = tiny_case("f0.20", 0.2);
    analysis::MeasuredCase m;
    m.mixture = "lab";
    m.dr = 2.5;
    m.fines_fraction = 0.2;
    analysis::MeasuredSeries d;
    for (int i = 0; i <= 20; ++i) {
        d.x.push_back(0.01 * i);
        d.y.push_back(0.015 * 0.01 * i);
    }
    m.series[analysis::Quantity::DischargedMass] = d;
    const analysis::MeasuredDataset measured{{m}};
    std::vector<SiloResult> results;
    for (int r = 0; r < 3; ++r) {
        c.run.seed = r + 1;
        results.push_back(engine(c));
    }
    const ModelComparison mc = compare_with_measured({c}, results, measured);
    ASSERT_EQ(mc.cases.size(), 1u);
    EXPECT_TRUE(mc.cases[0].flow_rate.present);
    EXPECT_EQ(mc.cases[0].flow_rate.source, "fit of discharged_mass");
    EXPECT_NEAR(mc.cases[0].flow_rate.measured, 0.015, 1e-9);
}

// ---------------------------------------------------------------- decision logic (synthetic engine)

TEST(DiagnosisLogic, NamesAHiddenRoughHopper) {
    std::vector<SiloCase> truth;
    for (const SiloCase& c : two_cases()) truth.push_back(find_candidate("hopper_roughness")->apply(c, {0.8, 1.6}));
    const DiagnosisReport r = diagnose_synthetic(truth);
    EXPECT_EQ(r.verdict, Verdict::cause_named) << to_text(r);
    ASSERT_FALSE(r.causes.empty());
    EXPECT_EQ(r.causes.front(), "hopper_roughness") << to_text(r);
    const CandidateResult& c = candidate(r, "hopper_roughness");
    EXPECT_GT(c.improvement, 0.0);
    EXPECT_GT(c.fitted[0], 0.55);
    EXPECT_EQ(c.rank, 1);
    ASSERT_EQ(c.gains.size(), 2u);
    for (const CaseGain& g : c.gains)
        if (g.held_out) {
            EXPECT_LT(std::abs(g.flow_relative_error_after), std::abs(g.flow_relative_error_before));
        }
    EXPECT_TRUE(r.baseline.discrepancy_significant);
    EXPECT_EQ(r.training_cases, std::vector<std::string>{"f0.20"});
    EXPECT_EQ(r.held_out_cases, std::vector<std::string>{"f0.40"});
}

TEST(DiagnosisLogic, NamesHiddenBatchFilling) {
    std::vector<SiloCase> truth;
    for (const SiloCase& c : two_cases()) truth.push_back(find_candidate("lab_filling")->apply(c, {0.25}));
    const DiagnosisReport r = diagnose_synthetic(truth);
    EXPECT_EQ(r.verdict, Verdict::cause_named) << to_text(r);
    ASSERT_FALSE(r.causes.empty());
    EXPECT_EQ(r.causes.front(), "lab_filling") << to_text(r);
}

TEST(DiagnosisLogic, NamesHiddenSizeSpread) {
    std::vector<SiloCase> truth;
    for (const SiloCase& c : two_cases()) truth.push_back(find_candidate("size_spread")->apply(c, {0.12}));
    const DiagnosisReport r = diagnose_synthetic(truth);
    ASSERT_FALSE(r.causes.empty()) << to_text(r);
    EXPECT_EQ(r.causes.front(), "size_spread") << to_text(r);
}

TEST(DiagnosisLogic, NamesHiddenParticleShape) {
    std::vector<SiloCase> truth;
    for (const SiloCase& c : two_cases()) truth.push_back(find_candidate("particle_shape")->apply(c, {2.4, 1.8}));
    const DiagnosisReport r = diagnose_synthetic(truth);
    EXPECT_EQ(r.verdict, Verdict::cause_named) << to_text(r);
    ASSERT_FALSE(r.causes.empty()) << to_text(r);
    EXPECT_EQ(r.causes.front(), "particle_shape") << to_text(r);
    EXPECT_GT(candidate(r, "particle_shape").fitted[0], 1.3) << "the fit elongates the coarse grains";
}

TEST(DiagnosisLogic, NoDiscrepancyForBaselineDataAcrossSeeds) {
    for (std::uint64_t seed : {900u, 901u, 902u, 903u, 904u}) {
        const DiagnosisReport r = diagnose_synthetic(two_cases(), {}, seed);
        EXPECT_EQ(r.verdict, Verdict::no_significant_discrepancy) << "seed " << seed << "\n" << to_text(r);
        EXPECT_TRUE(r.causes.empty());
    }
}

TEST(DiagnosisLogic, UnexplainedWhenNoCandidateHasTheEffect) {
    std::vector<SiloCase> truth = two_cases();
    for (SiloCase& c : truth) c.geometry.bin_height_m = 0.12;   // the synthetic engine's wiggle no candidate makes
    const DiagnosisReport r = diagnose_synthetic(truth);
    EXPECT_EQ(r.verdict, Verdict::unexplained) << to_text(r);
    EXPECT_TRUE(r.causes.empty());
}

TEST(DiagnosisLogic, TwoIndistinguishableCandidatesAreBothNamed) {
    // A registry with the hopper candidate twice under two names: the data cannot tell them apart.
    DiagnosisOptions o;
    o.registry = {*find_candidate("hopper_roughness"), *find_candidate("hopper_roughness"), *find_candidate("pair_rolling")};
    o.registry[1].name = "hopper_twin";
    std::vector<SiloCase> truth;
    for (const SiloCase& c : two_cases()) truth.push_back(find_candidate("hopper_roughness")->apply(c, {0.8, 1.6}));
    const DiagnosisReport r = diagnose_synthetic(truth, o);
    EXPECT_EQ(r.verdict, Verdict::cannot_tell_apart) << to_text(r);
    ASSERT_EQ(r.causes.size(), 2u);
    std::vector<std::string> causes = r.causes;
    std::sort(causes.begin(), causes.end());
    EXPECT_EQ(causes, (std::vector<std::string>{"hopper_roughness", "hopper_twin"}));
}

// Two effects hidden at once and one alone, 50 draws of the measured data each: how often the
// pair is named together, the first alone, or otherwise (the table in README, "Diagnosis"). The
// bounds hold for the draws from seeds 900, 1900 and 2900 on, with room (the README has them).
// Each effect has its own signature in the synthetic engine (the hopper: flow rate and late rise;
// the size spread: the middle dip; the pour: both ends); pair rolling is weak (4 % of the flow).
TEST(DiagnosisLogic, TwoCausesAreNamedTogetherAndOneIsNotJoinedByASecond) {
    struct Truth {
        std::vector<std::string> hidden;
        std::vector<double> values;
        int min_together, max_together;   // of 50 draws
    };
    const std::vector<Truth> truths = {
        {{"hopper_roughness", "size_spread"}, {0.8, 1.6, 0.12}, 34, 50},
        {{"hopper_roughness", "lab_filling"}, {0.8, 1.6, 0.25}, 20, 50},
        {{"lab_filling", "pair_rolling"}, {0.25, 1.5}, 0, 50},
        {{"hopper_roughness"}, {0.8, 1.6}, 0, 0},
        {{"lab_filling"}, {0.25}, 0, 0},
        {{"size_spread"}, {0.12}, 0, 0},
        {{"particle_shape"}, {2.4, 1.8}, 0, 0},
    };
    const SyntheticEngine engine;
    std::printf("hidden                          together  first alone  other  pair tried  largest z  runs/diagnosis\n");
    for (const Truth& t : truths) {
        const CandidateEffect effect = t.hidden.size() == 2
                                           ? combined_effect(*find_candidate(t.hidden[0]), *find_candidate(t.hidden[1]))
                                           : *find_candidate(t.hidden[0]);
        std::vector<SiloCase> truth;
        for (const SiloCase& c : two_cases()) truth.push_back(effect.apply(c, t.values));
        std::vector<std::string> hidden_sorted = t.hidden;
        std::sort(hidden_sorted.begin(), hidden_sorted.end());
        int together = 0, first_alone = 0, other = 0, tried = 0, runs = 0, wrong_pairs = 0;
        double largest_z = -std::numeric_limits<double>::infinity();   // pair vs best, over the draws
        for (std::uint64_t seed = 900; seed < 950; ++seed) {
            const DiagnosisReport r = diagnose_synthetic(truth, {}, seed);
            std::vector<std::string> causes = r.causes;
            std::sort(causes.begin(), causes.end());
            tried += r.pair.has_value();
            if (r.pair && std::isfinite(r.pair_vs_best_z)) largest_z = std::max(largest_z, r.pair_vs_best_z);
            runs += r.runs;
            EXPECT_LE(r.runs, DiagnosisOptions{}.run_budget);
            if (r.verdict == Verdict::causes_together && causes == hidden_sorted) {
                ++together;
                EXPECT_TRUE(r.pair && r.pair->explains);
                EXPECT_GE(r.pair_vs_best_z, DiagnosisOptions{}.improvement_z);
                EXPECT_NE(to_text(r).find("causes together: "), std::string::npos);
                EXPECT_EQ(to_json(r)["pair"]["name"], r.pair->name);
            } else if (r.verdict == Verdict::cause_named && r.causes.front() == t.hidden[0]) {
                ++first_alone;
            } else {
                ++other;
                wrong_pairs += r.verdict == Verdict::causes_together;
            }
        }
        std::printf("%-31s %8d  %11d  %5d  %10d  %9.2f  %14.1f\n", effect.name.c_str(), together, first_alone, other, tried,
                    largest_z, runs / 50.0);
        EXPECT_GE(together, t.min_together) << effect.name;
        EXPECT_LE(together, t.max_together) << effect.name;
        EXPECT_LE(wrong_pairs, 1) << effect.name << ": two causes named, not the hidden ones";
        if (t.hidden.size() == 1) {
            EXPECT_GE(first_alone, 44) << effect.name << " named alone";
            EXPECT_GE(tried, 33) << effect.name << ": a second candidate beat noise in most draws, so the pair was tried and refused";
        }
    }
}

TEST(DiagnosisLogic, TwoCausesCanBeSwitchedOff) {
    const CandidateEffect both = combined_effect(*find_candidate("hopper_roughness"), *find_candidate("size_spread"));
    std::vector<SiloCase> truth;
    for (const SiloCase& c : two_cases()) truth.push_back(both.apply(c, {0.8, 1.6, 0.12}));
    DiagnosisOptions o;
    o.two_causes = false;
    const DiagnosisReport r = diagnose_synthetic(truth, o);
    EXPECT_NE(r.verdict, Verdict::causes_together);
    EXPECT_FALSE(r.pair);
}

TEST(CandidateEffects, CombinedEffectSetsBothAndNestsWhereBothDo) {
    const SiloCase base = tiny_case("a", 0.3);
    const CandidateEffect both = combined_effect(*find_candidate("hopper_roughness"), *find_candidate("pair_rolling"));
    EXPECT_EQ(both.name, "hopper_roughness+pair_rolling");
    ASSERT_EQ(both.parameters.size(), 3u);
    const SiloCase c = both.apply(base, {0.8, 2.0, 1.2});
    EXPECT_DOUBLE_EQ(c.contact.coarse_hopper.sliding_friction, 0.8);
    EXPECT_DOUBLE_EQ(c.contact.coarse_fines.rolling_friction, 1.2);
    const auto values = both.baseline_values(base);
    ASSERT_TRUE(values);
    EXPECT_EQ(case_to_json(both.apply(base, *values)), case_to_json(base));
    const CandidateEffect with_pour = combined_effect(*find_candidate("lab_filling"), *find_candidate("pair_rolling"));
    EXPECT_FALSE(with_pour.baseline_values(base)) << "a stream fill is no member of the pour family";
    EXPECT_THROW(both.apply(base, {0.8, 2.0}), std::invalid_argument) << "three parameters";
    EXPECT_THROW(combined_effect(*find_candidate("pair_rolling"), *find_candidate("pair_rolling")), std::invalid_argument);
    ASSERT_TRUE(resolve_candidate("lab_filling+pair_rolling"));
    EXPECT_EQ(resolve_candidate("lab_filling+pair_rolling")->parameters.size(), 2u);
    EXPECT_FALSE(resolve_candidate("lab_filling+nothing"));
    EXPECT_FALSE(resolve_candidate("pair_rolling+pair_rolling"));
}

TEST(DiagnosisLogic, ReportJsonTextPlotsAndProgress) {
    std::vector<SiloCase> truth;
    for (const SiloCase& c : two_cases()) truth.push_back(find_candidate("hopper_roughness")->apply(c, {0.8, 1.6}));
    const SyntheticEngine engine;
    std::vector<DiagnosisProgress> seen;
    DiagnosisOptions o;
    o.max_runs_per_batch = 3;
    const DiagnosisReport r = diagnose(two_cases(), synthetic_measured(truth, engine), o, engine.runner(),
                                       [&](const DiagnosisProgress& p) { seen.push_back(p); });
    ASSERT_FALSE(seen.empty());
    EXPECT_EQ(seen.front().stage, "baseline");
    EXPECT_EQ(seen.back().stage, "done");
    EXPECT_DOUBLE_EQ(seen.back().fraction, 1.0);
    for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_GE(seen[i].runs_done, seen[i - 1].runs_done);
    EXPECT_EQ(seen.back().runs_done, r.runs);

    const nlohmann::json j = to_json(r);
    EXPECT_EQ(j["verdict"], "cause_named");
    EXPECT_EQ(j.at("causes").at(0), "hopper_roughness");
    EXPECT_EQ(j["candidates"].size(), 5u);
    for (const auto& c : j["candidates"]) EXPECT_TRUE(c["evaluated"].get<bool>()) << c["name"];
    EXPECT_TRUE(j["candidates"][0]["fitted"].contains("hopper_sliding_friction"));
    EXPECT_TRUE(j["baseline"]["cases"][0]["regions"].contains("final_rise"));
    EXPECT_EQ(nlohmann::json::parse(j.dump())["verdict"], "cause_named");
    const std::string text = to_text(r);
    EXPECT_NE(text.find("cause: hopper_roughness"), std::string::npos);
    EXPECT_NE(text.find("WHAT THE BASELINE GETS WRONG"), std::string::npos);
    EXPECT_NE(text.find("particle_shape"), std::string::npos);
    const auto plots = diagnosis_plots(r);
    EXPECT_TRUE(plots.count("f0.20_fines_ratio.svg"));
    EXPECT_TRUE(plots.count("f0.40_residuals.svg"));
    EXPECT_TRUE(plots.count("flow_rate.svg"));
    EXPECT_NE(plots.at("f0.20_fines_ratio.svg").find("hopper_roughness"), std::string::npos);
}

TEST(DiagnosisLogic, BadInputs) {
    const SyntheticEngine engine;
    const analysis::MeasuredDataset measured = synthetic_measured(two_cases(), engine);
    DiagnosisOptions o;
    o.baseline_replicates = 1;
    EXPECT_THROW(diagnose(two_cases(), measured, o, engine.runner()), std::invalid_argument);
    o = {};
    o.candidates = {"nope"};
    EXPECT_THROW(diagnose(two_cases(), measured, o, engine.runner()), std::invalid_argument);
    o = {};
    EXPECT_THROW(diagnose({two_cases()[0]}, measured, o, engine.runner()), std::invalid_argument) << "nothing to hold out";
    o.held_out_cases = {"f0.20", "f0.40"};
    EXPECT_THROW(diagnose(two_cases(), measured, o, engine.runner()), std::invalid_argument) << "nothing to train on";
    o = {};
    std::atomic<bool> stop{true};
    o.stop_requested = &stop;
    EXPECT_THROW(diagnose(two_cases(), measured, o, engine.runner()), DiagnosisCancelled);
    const DiagnosisRunner short_runner = [](const std::vector<SiloCase>&) { return std::vector<SiloResult>{}; };
    EXPECT_THROW(diagnose(two_cases(), measured, {}, short_runner), std::runtime_error);
}

TEST(DiagnosisLogic, FailedRunsMakeACandidateUnscorableNotTheDiagnosisFail) {
    // The engine "fails" (no samples, no flow) whenever the hopper is made rough.
    const SyntheticEngine engine;
    const DiagnosisRunner runner = [engine](const std::vector<SiloCase>& cases) {
        std::vector<SiloResult> out;
        for (const SiloCase& c : cases) {
            if (c.contact.coarse_hopper.sliding_friction > 0.5) {
                SiloResult failed;
                failed.case_name = c.name;
                failed.warnings = {"run failed: synthetic"};
                out.push_back(failed);
            } else {
                out.push_back(engine(c));
            }
        }
        return out;
    };
    std::vector<SiloCase> truth;
    for (const SiloCase& c : two_cases()) truth.push_back(find_candidate("lab_filling")->apply(c, {0.25}));
    const DiagnosisReport r = diagnose(two_cases(), synthetic_measured(truth, engine), {}, runner);
    const CandidateResult& h = candidate(r, "hopper_roughness");
    EXPECT_FALSE(h.significant);
    for (const FitProbe& p : h.probes)
        if (p.parameters[0] > 0.5) {
            EXPECT_TRUE(std::isinf(p.training_chi_square));
        }
    ASSERT_FALSE(r.causes.empty()) << to_text(r);
    EXPECT_EQ(r.causes.front(), "lab_filling");
}

// ---------------------------------------------------------------- sequential design (synthetic engine)

namespace {

// A lean start: two baseline replicates, one per probe, three candidates (16 runs for the
// fixed stages here), so the run budget leaves room for replicates.
DiagnosisOptions lean_options(int run_budget) {
    DiagnosisOptions o;
    o.baseline_replicates = 2;
    o.fit_replicates = 1;
    o.candidates = {"hopper_roughness", "lab_filling", "size_spread"};
    o.run_budget = run_budget;
    o.decision_margin = 1.0;   // the synthetic draws below put about half their decisions within it
    return o;
}

std::vector<SiloCase> with_rough_hopper(double sliding, double rolling_factor) {
    std::vector<SiloCase> truth;
    for (const SiloCase& c : two_cases()) truth.push_back(find_candidate("hopper_roughness")->apply(c, {sliding, rolling_factor}));
    return truth;
}

// The report without what differs between two runs of the same diagnosis (wall times) or
// between two budgets (the options and the sequential design's own record).
nlohmann::json outcome_json(const DiagnosisReport& r) {
    nlohmann::json j = to_json(r);
    for (const char* key : {"wall_seconds", "stages", "options", "decisions", "sequential_stop", "summary"}) j.erase(key);
    return j;
}

const Decision* decision(const DiagnosisReport& r, const std::string& name) {
    for (const Decision& d : r.decisions)
        if (d.name == name) return &d;
    return nullptr;
}

}  // namespace

TEST(DiagnosisSequential, ClearDecisionsSpendNoExtraRuns) {
    // Over draws of the measured data: where every decision is clear after the fixed stages, a
    // roomy budget spends nothing more; where one is marginal, it gets replicates. Both happen
    // among these draws (about half each), so neither branch is untested.
    const std::vector<SiloCase> truth = with_rough_hopper(0.8, 1.6);
    int all_clear = 0, some_marginal = 0;
    for (std::uint64_t seed = 900; seed < 912; ++seed) {
        const DiagnosisReport tight = diagnose_synthetic(truth, lean_options(1), seed);
        const DiagnosisReport roomy = diagnose_synthetic(truth, lean_options(200), seed);
        const bool marginal = std::any_of(tight.decisions.begin(), tight.decisions.end(), [](const Decision& d) { return d.marginal; });
        if (marginal) {
            ++some_marginal;
            EXPECT_GT(roomy.runs, tight.runs) << "seed " << seed << ": a marginal decision gets replicates\n" << to_text(roomy);
            continue;
        }
        ++all_clear;
        EXPECT_EQ(roomy.verdict, Verdict::cause_named) << to_text(roomy);
        EXPECT_EQ(roomy.sequential_stop, "every decision is clear") << to_text(roomy);
        EXPECT_EQ(roomy.runs, tight.runs) << "seed " << seed << ": a budget unused by clear decisions is not spent";
        EXPECT_EQ(outcome_json(roomy), outcome_json(tight));
        EXPECT_NE(decision(roomy, "held_out_improvement"), nullptr) << "the baseline is off: the candidates decide";
        for (const Decision& d : roomy.decisions) {
            EXPECT_EQ(d.runs_added, 0) << d.name;
            EXPECT_GE(std::abs(d.z - d.threshold), 1.0) << d.name;
        }
        for (const StageSpend& st : roomy.stages) EXPECT_NE(st.stage, "replicates");
    }
    EXPECT_GE(all_clear, 3);
    EXPECT_GE(some_marginal, 3);
}

TEST(DiagnosisSequential, BaselineWithinNoiseSpendsNothingOnTheCandidates) {
    const DiagnosisReport r = diagnose_synthetic(two_cases(), lean_options(200), 901);
    EXPECT_EQ(r.verdict, Verdict::no_significant_discrepancy) << to_text(r);
    ASSERT_EQ(r.decisions.size(), 1u) << to_text(r) << "\nthe candidates do not decide when the baseline is clearly within noise";
    EXPECT_EQ(r.decisions[0].name, "baseline_discrepancy");
    EXPECT_FALSE(r.decisions[0].marginal);
    EXPECT_EQ(r.runs, diagnose_synthetic(two_cases(), lean_options(1), 901).runs);
}

TEST(DiagnosisSequential, MarginalDecisionsGetReplicatesUntilTheBudget) {
    // A margin wider than any z distance here makes every decision marginal: replicates are
    // added to the closest one until the next would pass the budget.
    DiagnosisOptions o = lean_options(40);
    o.decision_margin = 10.0;
    const std::vector<SiloCase> truth = with_rough_hopper(0.8, 1.6);
    const int fixed_runs = diagnose_synthetic(truth, lean_options(1)).runs;
    std::vector<DiagnosisProgress> seen;
    const SyntheticEngine engine;
    const DiagnosisReport r = diagnose(two_cases(), synthetic_measured(truth, engine), o, engine.runner(),
                                       [&](const DiagnosisProgress& p) { seen.push_back(p); });
    EXPECT_TRUE(r.sequential_stop == "the run budget is spent" || r.sequential_stop == "every decision is clear")
        << to_text(r);
    EXPECT_LE(r.runs, 40);
    EXPECT_GT(r.runs, 40 - 2 * 2 - 2) << "stops only when the next replicate (at most 6 runs here) would not fit";
    int added = 0;
    for (const Decision& d : r.decisions) added += d.runs_added;
    EXPECT_EQ(added, r.runs - fixed_runs);
    ASSERT_FALSE(r.stages.empty());
    EXPECT_EQ(r.stages.back().stage, "replicates");
    EXPECT_EQ(r.stages.back().runs, r.runs - fixed_runs);
    const Decision* base = decision(r, "baseline_discrepancy");
    ASSERT_NE(base, nullptr);
    EXPECT_TRUE(base->marginal);
    EXPECT_GT(base->replicates, 2) << "baseline replicates were added";
    const std::string text = to_text(r);
    EXPECT_NE(text.find("baseline_discrepancy (baseline): z"), std::string::npos) << text;
    EXPECT_NE(text.find("MARGINAL"), std::string::npos) << text;
    EXPECT_NE(r.summary.find("Marginal: baseline_discrepancy"), std::string::npos) << r.summary;
    EXPECT_TRUE(std::any_of(seen.begin(), seen.end(), [](const DiagnosisProgress& p) { return p.stage == "replicates"; }));
    // Deterministic: the same inputs and seed give the same runs and the same report.
    const DiagnosisReport again = diagnose(two_cases(), synthetic_measured(truth, engine), o, engine.runner());
    EXPECT_EQ(outcome_json(again), outcome_json(r));
    EXPECT_EQ(again.runs, r.runs);
}

TEST(DiagnosisSequential, RunsToClearFollowTheSquareRootOfTheReplicates) {
    Decision d;
    d.threshold = 2.33;
    d.replicates = 2;
    d.runs_per_replicate = 3;
    d.z = 2.0;   // needs 2 (3.33 / 2)^2 = 5.54 replicates: 4 more, 12 runs
    EXPECT_EQ(runs_to_clear(d, 1.0), 12);
    d.z = 3.5;
    EXPECT_EQ(runs_to_clear(d, 1.0), 0) << "already beyond the margin";
    d.z = -0.5;
    EXPECT_EQ(runs_to_clear(d, 1.0), -1) << "no signal for more runs to sharpen";
}

TEST(DiagnosisSequential, ProgressCarriesTheStageStepAndAnEta) {
    const SyntheticEngine engine;
    std::vector<DiagnosisProgress> seen;
    DiagnosisOptions o = lean_options(40);
    o.max_runs_per_batch = 2;
    const DiagnosisReport r = diagnose(two_cases(), synthetic_measured(with_rough_hopper(0.8, 1.6), engine), o, engine.runner(),
                                       [&](const DiagnosisProgress& p) { seen.push_back(p); });
    ASSERT_FALSE(seen.empty());
    EXPECT_TRUE(std::isnan(seen.front().eta_seconds)) << "no run timed yet";
    bool saw_eta = false;
    for (const DiagnosisProgress& p : seen) {
        EXPECT_LE(p.stage_runs_done, p.stage_runs_planned) << p.stage;
        if (p.runs_done > 0) {
            EXPECT_GE(p.seconds_per_run, 0.0);
            EXPECT_NEAR(p.eta_seconds, p.seconds_per_run * (p.runs_planned - p.runs_done), 1e-9);
            EXPECT_NEAR(p.stage_eta_seconds, p.seconds_per_run * (p.stage_runs_planned - p.stage_runs_done), 1e-9);
            EXPECT_LE(p.stage_eta_seconds, p.eta_seconds + 1e-9) << "a step is part of what is left";
            saw_eta = true;
        }
    }
    EXPECT_TRUE(saw_eta);
    EXPECT_DOUBLE_EQ(seen.back().eta_seconds, 0.0) << "done";
    int runs = 0;
    std::vector<std::string> stage_names;
    for (const StageSpend& s : r.stages) {
        runs += s.runs;
        stage_names.push_back(s.stage);
        EXPECT_GE(s.wall_seconds, 0.0);
    }
    EXPECT_EQ(runs, r.runs);
    EXPECT_EQ(stage_names.front(), "baseline");
    EXPECT_NE(std::find(stage_names.begin(), stage_names.end(), "held_out"), stage_names.end());
    EXPECT_NE(to_text(r).find("baseline " + std::to_string(r.stages.front().runs) + " runs"), std::string::npos);
}

TEST(DiagnosisSequential, AWeakEffectGetsBaselineReplicatesAndTheReportNamesWhatStayedMarginal) {
    // A hopper barely rougher than the baseline's: in most draws of the measured data (19 of 20
    // seeds measured) the baseline's discrepancy is within the margin of its threshold after the
    // fixed stages, so baseline replicates are added until it is clear or the budget is spent.
    // Agreement at 2 replicates, so that the baseline comes to the fixed stages unsettled.
    const std::vector<SiloCase> truth = with_rough_hopper(0.75, 1.0);
    DiagnosisOptions tight = lean_options(1), roomy = lean_options(40);
    tight.agreement_replicates = roomy.agreement_replicates = 2;
    int marginal_draws = 0, baseline_replicated = 0;
    for (std::uint64_t seed = 900; seed < 910; ++seed) {
        const DiagnosisReport fixed_only = diagnose_synthetic(truth, tight, seed);
        const Decision* before = decision(fixed_only, "baseline_discrepancy");
        ASSERT_NE(before, nullptr);
        if (!before->marginal) continue;
        ++marginal_draws;
        EXPECT_EQ(fixed_only.sequential_stop, "the fixed stages left too little of the run budget");

        const DiagnosisReport r = diagnose_synthetic(truth, roomy, seed);
        EXPECT_TRUE(r.sequential_stop == "the run budget is spent" || r.sequential_stop == "every decision is clear")
            << to_text(r);
        EXPECT_LE(r.runs, 40);
        EXPECT_GT(r.runs, fixed_only.runs);
        // The replicates go to the decision closest to its threshold: the baseline's, unless
        // another came closer.
        // (A baseline replicate added before the fit can change how many refinements the fit
        // makes, so the added runs are counted from r's own stages.)
        int added = 0, beyond_fixed = 0;
        for (const Decision& d : r.decisions) added += d.runs_added;
        for (const StageSpend& st : r.stages)
            beyond_fixed += st.stage == "replicates" || st.stage == "two_causes" ? st.runs
                            : st.stage == "baseline"                           ? st.runs - 2 * roomy.baseline_replicates
                                                                               : 0;
        EXPECT_EQ(added, beyond_fixed) << "seed " << seed;
        const Decision* after = decision(r, "baseline_discrepancy");
        ASSERT_NE(after, nullptr);
        baseline_replicated += after->runs_added > 0;
        EXPECT_GE(after->replicates, 2 + after->runs_added / 2) << "one replicate: one run per mixture (more where a candidate needed its pair)";
        if (after->marginal) {
            EXPECT_NE(to_text(r).find("baseline_discrepancy (baseline): z"), std::string::npos);
            EXPECT_NE(r.summary.find("Marginal: baseline_discrepancy"), std::string::npos) << r.summary;
            EXPECT_NE(after->runs_to_clear, 0);
        }
    }
    EXPECT_GE(marginal_draws, 7) << "of 10 draws";
    EXPECT_GE(baseline_replicated, marginal_draws / 2) << "the baseline's decision got replicates in most marginal draws";
}

TEST(DiagnosisSequential, ABaselineWithinNoiseIsSettledBeforeAnyCandidateIsFitted) {
    const DiagnosisOptions o;
    for (std::uint64_t seed : {900u, 901u, 902u, 903u, 904u}) {
        const DiagnosisReport r = diagnose_synthetic(two_cases(), o, seed);
        ASSERT_EQ(r.verdict, Verdict::no_significant_discrepancy) << "seed " << seed << "\n" << to_text(r);
        ASSERT_EQ(r.stages.size(), 1u) << to_text(r);
        EXPECT_EQ(r.stages.front().stage, "baseline");
        const Decision* d = decision(r, "baseline_discrepancy");
        ASSERT_NE(d, nullptr);
        EXPECT_GE(d->replicates, o.agreement_replicates);
        EXPECT_FALSE(d->marginal);
        EXPECT_EQ(r.runs, 2 * d->replicates) << "one run per mixture and replicate, nothing else";
        EXPECT_EQ(d->runs_added, r.runs - 2 * o.baseline_replicates);
        for (const CandidateResult& c : r.candidates) {
            EXPECT_FALSE(c.evaluated) << c.name;
            EXPECT_NE(c.note.find("nothing to explain"), std::string::npos) << c.note;
        }
    }
}

TEST(DiagnosisSequential, AgreementReplicatesFindDiscrepanciesThatTwoReplicatesHide) {
    // Over 100 draws of the measured data (one run per mixture): a hopper a little rougher than
    // the baseline's, and the baseline itself. Against 2 baseline replicates the spread's own
    // uncertainty hides much of the discrepancy; against agreement_replicates (6) more of it is
    // found, with no false alarm. (Draws from seeds 1000, 2000 and 3000 on: 23 -> 47, 37 -> 55,
    // 33 -> 43 found; no false alarm in any.)
    const std::vector<SiloCase> rough = with_rough_hopper(0.6, 1.0);
    DiagnosisOptions two, six;
    two.agreement_replicates = 2;
    two.two_causes = six.two_causes = false;
    int found_two = 0, found_six = 0, false_two = 0, false_six = 0;
    const int draws = 100;
    for (std::uint64_t seed = 1000; seed < 1000 + draws; ++seed) {
        found_two += diagnose_synthetic(rough, two, seed).baseline.discrepancy_significant;
        found_six += diagnose_synthetic(rough, six, seed).baseline.discrepancy_significant;
        false_two += diagnose_synthetic(two_cases(), two, seed).baseline.discrepancy_significant;
        false_six += diagnose_synthetic(two_cases(), six, seed).baseline.discrepancy_significant;
    }
    std::printf("baseline significant, of %d draws: rough hopper %d (2 replicates) -> %d (6); nothing hidden %d -> %d\n",
                draws, found_two, found_six, false_two, false_six);
    EXPECT_GE(found_six, found_two + 5);
    EXPECT_GE(found_six, 30);
    EXPECT_LE(false_six, 3);
}

// ---------------------------------------------------------------- bench/diagnosis_power's tally

TEST(DiagnosisPower, EachVerdictFallsInItsCellOfTheConfusionMatrix) {
    using granary::bench::classify;
    using granary::bench::PowerOutcome;
    EXPECT_EQ(classify("hopper_roughness", "cause_named", {"hopper_roughness"}), PowerOutcome::right);
    EXPECT_EQ(classify("hopper_roughness", "cause_named", {"pair_rolling"}), PowerOutcome::wrong_cause);
    EXPECT_EQ(classify("hopper_roughness", "cannot_tell_apart", {"pair_rolling", "hopper_roughness"}),
              PowerOutcome::cannot_tell_apart);
    EXPECT_EQ(classify("hopper_roughness", "cannot_tell_apart", {"pair_rolling", "size_spread"}), PowerOutcome::wrong_cause);
    EXPECT_EQ(classify("hopper_roughness", "unexplained", {}), PowerOutcome::unexplained);
    EXPECT_EQ(classify("hopper_roughness", "no_significant_discrepancy", {}), PowerOutcome::missed);
    EXPECT_EQ(classify("baseline", "no_significant_discrepancy", {}), PowerOutcome::right);
    EXPECT_EQ(classify("baseline", "cause_named", {"size_spread"}), PowerOutcome::false_alarm);
    EXPECT_EQ(classify("baseline", "unexplained", {}), PowerOutcome::false_alarm);
    EXPECT_EQ(classify("baseline", "causes_together", {"size_spread", "pair_rolling"}), PowerOutcome::false_alarm);
    EXPECT_EQ(classify("hopper_roughness", "causes_together", {"hopper_roughness", "pair_rolling"}), PowerOutcome::wrong_cause)
        << "a second cause that is not there";
    const std::string two = "hopper_roughness+lab_filling";
    EXPECT_EQ(classify(two, "causes_together", {"lab_filling", "hopper_roughness"}), PowerOutcome::right);
    EXPECT_EQ(classify(two, "cannot_tell_apart", {"hopper_roughness", "lab_filling"}), PowerOutcome::cannot_tell_apart);
    EXPECT_EQ(classify(two, "cause_named", {"hopper_roughness"}), PowerOutcome::one_of_two);
    EXPECT_EQ(classify(two, "causes_together", {"hopper_roughness", "size_spread"}), PowerOutcome::one_of_two);
    EXPECT_EQ(classify(two, "cause_named", {"size_spread"}), PowerOutcome::wrong_cause);
    EXPECT_EQ(classify(two, "unexplained", {}), PowerOutcome::unexplained);
    EXPECT_THROW(classify("baseline", "maybe", {}), std::invalid_argument);
}

TEST(DiagnosisPower, TallyCountsOutcomesRunsAndTimePerHiddenEffectAndConfiguration) {
    const auto record = [](const std::string& hidden, const std::string& verdict, std::vector<std::string> causes, int runs,
                           double wall, const std::string& config = "lean") {
        return nlohmann::json{{"hidden", hidden}, {"verdict", verdict}, {"causes", causes}, {"runs", runs},
                              {"wall_seconds", wall}, {"config", config}};
    };
    const std::vector<nlohmann::json> records = {
        record("lab_filling", "cause_named", {"lab_filling"}, 30, 100.0),
        record("lab_filling", "cannot_tell_apart", {"lab_filling", "size_spread"}, 40, 140.0),
        record("lab_filling", "cause_named", {"lab_filling"}, 36, 120.0),
        record("baseline", "no_significant_discrepancy", {}, 20, 60.0),
        record("baseline", "unexplained", {}, 26, 80.0),
        record("lab_filling", "unexplained", {}, 50, 500.0, "other options"),
    };
    const auto rows = granary::bench::tally(records, "lean");
    ASSERT_EQ(rows.size(), 2u);
    const granary::bench::PowerRow& filling = rows.at("lab_filling");
    EXPECT_EQ(filling.experiments, 3) << "the other configuration's record is left out";
    EXPECT_EQ(filling.counts.at(granary::bench::PowerOutcome::right), 2);
    EXPECT_EQ(filling.counts.at(granary::bench::PowerOutcome::cannot_tell_apart), 1);
    EXPECT_EQ(filling.counts.count(granary::bench::PowerOutcome::unexplained), 0u);
    EXPECT_EQ(filling.runs, 106);
    EXPECT_DOUBLE_EQ(filling.wall_seconds, 360.0);
    const granary::bench::PowerRow& none = rows.at("baseline");
    EXPECT_EQ(none.counts.at(granary::bench::PowerOutcome::right), 1);
    EXPECT_EQ(none.counts.at(granary::bench::PowerOutcome::false_alarm), 1);
    EXPECT_EQ(granary::bench::tally(records).at("lab_filling").experiments, 4) << "no configuration given: every record";
    const std::string table = granary::bench::table_text(rows);
    EXPECT_NE(table.find("false_alarm"), std::string::npos);
    EXPECT_NE(table.find("lab_filling"), std::string::npos);
    EXPECT_NE(table.find("35.3"), std::string::npos) << "mean runs per diagnosis\n" << table;
}
