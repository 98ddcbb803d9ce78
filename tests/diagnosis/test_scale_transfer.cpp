// The diagnosis fitted at a reduced scale and confirmed at the measured one
// (diagnosis/scale_transfer.hpp), on the synthetic engine of test_diagnosis_support.hpp: the
// runs it makes at each scale, a fit that carries over, one that does not, and nothing to confirm.
#include <cmath>

#include <gtest/gtest.h>

#include "diagnosis/report.hpp"
#include "diagnosis/scale_transfer.hpp"
#include "test_diagnosis_support.hpp"

using namespace granary::silo;
using namespace granary::diagnosis;
using granary::diagnosis::test::measured_one_run_each;
using granary::diagnosis::test::SyntheticEngine;
using granary::diagnosis::test::tiny_case;
using granary::diagnosis::test::two_cases;
namespace analysis = granary::analysis;

namespace {

std::vector<SiloCase> rough_hopper_truth() {
    std::vector<SiloCase> truth;
    for (const SiloCase& c : two_cases()) truth.push_back(find_candidate("hopper_roughness")->apply(c, {0.8, 1.6}));
    return truth;
}

// Records the cases it is handed.
struct RecordingRunner {
    DiagnosisRunner inner;
    std::shared_ptr<std::vector<SiloCase>> seen = std::make_shared<std::vector<SiloCase>>();
    DiagnosisRunner runner() const {
        return [inner = inner, seen = seen](const std::vector<SiloCase>& cases) {
            seen->insert(seen->end(), cases.begin(), cases.end());
            return inner(cases);
        };
    }
};

DiagnosisOptions at_a_quarter() {
    DiagnosisOptions o;
    o.fit_scale = 0.25;
    return o;
}

}  // namespace

TEST(ScaleTransfer, AFitAtAQuarterOfTheFillThatHoldsAtEveryScaleCarriesOver) {
    const SyntheticEngine engine;   // scale-invariant: what is fitted small holds large
    RecordingRunner rec{engine.runner()};
    const ScaleTransferReport r =
        diagnose_across_scales(two_cases(), measured_one_run_each(rough_hopper_truth(), engine.runner()), at_a_quarter(), rec.runner());
    ASSERT_EQ(r.reduced.causes, std::vector<std::string>{"hopper_roughness"}) << to_text(r);
    ASSERT_EQ(r.confirmations.size(), 1u);
    EXPECT_TRUE(r.carries_over) << to_text(r);
    EXPECT_TRUE(r.confirmations[0].carries_over);
    EXPECT_GT(r.confirmations[0].candidate.improvement_z, at_a_quarter().improvement_z);
    // The reduced diagnosis ran on the cases shrunk as run.scale with scale_geometry does; the
    // confirmation: baseline and cause, 2 replicates on each of the 2 cases, at their own scale.
    const SiloCase full = two_cases()[0];
    ASSERT_EQ(rec.seen->size(), static_cast<std::size_t>(r.runs_reduced + r.runs_at_scale));
    EXPECT_EQ(r.runs_at_scale, 8);
    for (std::size_t i = 0; i < rec.seen->size(); ++i) {
        const SiloCase& c = (*rec.seen)[i];
        const bool reduced = i < static_cast<std::size_t>(r.runs_reduced);
        EXPECT_EQ(c.scale, reduced ? 0.25 : 1.0) << i;
        EXPECT_DOUBLE_EQ(c.fill_mass_kg, full.fill_mass_kg * (reduced ? 0.25 : 1.0)) << i;
        EXPECT_DOUBLE_EQ(c.geometry.bin_diameter_m, full.geometry.bin_diameter_m * (reduced ? std::cbrt(0.25) : 1.0)) << i;
        EXPECT_EQ(c.geometry.outlet_diameter_m, full.geometry.outlet_diameter_m) << i;
    }
    const nlohmann::json j = to_json(r);
    EXPECT_EQ(j["scale_transfer"]["carries_over"], true);
    EXPECT_EQ(j["scale_transfer"]["confirmations"][0]["candidate"], "hopper_roughness");
    EXPECT_EQ(j["runs"], r.runs_reduced + r.runs_at_scale);
    EXPECT_NE(to_text(r).find("carries over"), std::string::npos);
}

TEST(ScaleTransfer, AFitThatDependsOnTheScaleDoesNotCarryOver) {
    // An engine whose hopper friction (sliding and rolling) acts six times as strongly in
    // the shrunk silo: the reduced fit finds values barely above the baseline's, which at the
    // measured scale remove little of the misfit.
    const SyntheticEngine engine;
    const double base_rolling = two_cases()[0].contact.coarse_hopper.rolling_friction;
    const DiagnosisRunner scale_dependent = [engine, base_rolling](const std::vector<SiloCase>& cases) {
        constexpr double kAmplify = 6.0;
        std::vector<SiloResult> out;
        for (SiloCase c : cases) {
            if (c.scale < 1) {
                PairSpec& hopper = c.contact.coarse_hopper;
                hopper.sliding_friction = 0.4 + kAmplify * (hopper.sliding_friction - 0.4);
                hopper.rolling_friction = base_rolling + kAmplify * (hopper.rolling_friction - base_rolling);
            }
            out.push_back(engine(c));
        }
        return out;
    };
    const ScaleTransferReport r = diagnose_across_scales(two_cases(), measured_one_run_each(rough_hopper_truth(), scale_dependent),
                                                         at_a_quarter(), scale_dependent);
    ASSERT_FALSE(r.reduced.causes.empty()) << to_text(r);
    ASSERT_FALSE(r.confirmations.empty());
    EXPECT_FALSE(r.carries_over) << to_text(r);
    EXPECT_NE(r.summary.find("does not carry over"), std::string::npos) << r.summary;
}

TEST(ScaleTransfer, NothingNamedAtTheReducedScaleMakesNoRunAtTheMeasuredOne) {
    const SyntheticEngine engine;
    const ScaleTransferReport r =
        diagnose_across_scales(two_cases(), measured_one_run_each(two_cases(), engine.runner()), at_a_quarter(), engine.runner());
    EXPECT_EQ(r.reduced.verdict, Verdict::no_significant_discrepancy) << to_text(r);
    EXPECT_EQ(r.runs_at_scale, 0);
    EXPECT_TRUE(r.confirmations.empty());
    EXPECT_FALSE(r.carries_over);
    EXPECT_TRUE(to_json(r)["scale_transfer"]["baseline_at_scale"].is_null());
}

TEST(ScaleTransfer, AFitScaleOfOneOrAMeshThatCannotShrinkIsRefusedBeforeAnyRun) {
    const SyntheticEngine engine;
    int runs = 0;
    const DiagnosisRunner counting = [&](const std::vector<SiloCase>& cases) {
        runs += static_cast<int>(cases.size());
        return engine.runner()(cases);
    };
    const analysis::MeasuredDataset measured = measured_one_run_each(two_cases(), engine.runner());
    try {
        diagnose_across_scales(two_cases(), measured, DiagnosisOptions{}, counting);
        ADD_FAILURE() << "fit_scale 1 accepted";
    } catch (const DiagnosisError& e) {
        EXPECT_EQ(e.field, "/fit_scale");
    }
    std::vector<SiloCase> meshed = two_cases();
    MeshRef mesh;
    mesh.sha256 = std::string(64, 'a');
    meshed[1].geometry.bin_stl = mesh;
    try {
        diagnose_across_scales(meshed, measured, at_a_quarter(), counting);
        ADD_FAILURE() << "an STL case accepted";
    } catch (const DiagnosisError& e) {
        EXPECT_EQ(e.field, "/fit_scale");
        EXPECT_NE(e.reason.find("f0.40"), std::string::npos) << e.reason;
    }
    EXPECT_EQ(runs, 0);
}

TEST(ScaleTransfer, TwoCausesNamedTogetherAreConfirmedAsOneModel) {
    const SyntheticEngine engine;
    const CandidateEffect both = combined_effect(*find_candidate("hopper_roughness"), *find_candidate("size_spread"));
    std::vector<SiloCase> truth;
    for (const SiloCase& c : two_cases()) truth.push_back(both.apply(c, {0.8, 1.6, 0.12}));
    RecordingRunner rec{engine.runner()};
    const ScaleTransferReport r =
        diagnose_across_scales(two_cases(), measured_one_run_each(truth, engine.runner()), at_a_quarter(), rec.runner());
    ASSERT_EQ(r.reduced.verdict, Verdict::causes_together) << to_text(r);
    ASSERT_EQ(r.confirmations.size(), 1u) << "the pair, not each cause alone";
    EXPECT_EQ(r.confirmations[0].candidate.name, "hopper_roughness+size_spread");
    EXPECT_EQ(r.runs_at_scale, 8) << "baseline and the pair, 2 replicates on each of the 2 cases";
    const SiloCase& confirmed = rec.seen->back();
    EXPECT_EQ(confirmed.scale, 1.0);
    EXPECT_DOUBLE_EQ(confirmed.contact.coarse_hopper.sliding_friction, r.reduced.pair->fitted[0]) << "both effects switched on";
    EXPECT_EQ(confirmed.species[0].distribution, SizeDistribution::uniform_diameter);
    EXPECT_TRUE(r.carries_over) << to_text(r);
}
