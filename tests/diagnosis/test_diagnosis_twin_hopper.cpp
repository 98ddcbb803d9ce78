// Twin experiment: "measured" data from the engine with a rough hopper wall (sliding friction 0.85
// instead of 0.4, rolling friction x 1.8), which the analysis is not told; the diagnosis of the
// baseline model must name hopper_roughness and show a positive held-out gain.
//
// Why this effect is detectable at the tiny scale: the bed sits in the hopper, so the hopper wall
// friction sets the flow rate (about -25 %, against a 3-5 % seed-to-seed spread of one run).
#include <gtest/gtest.h>

#include "test_diagnosis_support.hpp"

using namespace granary::silo;
using namespace granary::diagnosis;
using namespace granary::diagnosis::test;

TEST(DiagnosisTwin, NamesAHiddenRoughHopper) {
    const TwinOutcome out = run_twin_experiment([](SiloCase& c) {
        c.contact.coarse_hopper.sliding_friction = c.contact.fines_hopper.sliding_friction = 0.85;
        c.contact.coarse_hopper.rolling_friction *= 1.8;
        c.contact.fines_hopper.rolling_friction *= 1.8;
    });
    const DiagnosisReport& r = out.report;

    // What the model gets wrong: the baseline flows too fast, beyond noise, in every case.
    EXPECT_TRUE(r.baseline.discrepancy_significant);
    for (const CaseComparison& c : r.baseline.cases) {
        EXPECT_TRUE(c.flow_rate.significant) << c.case_name;
        EXPECT_GT(c.flow_rate.relative_error, 0.1) << c.case_name;
    }

    // The cause, alone.
    EXPECT_EQ(r.verdict, Verdict::cause_named);
    EXPECT_EQ(r.causes, std::vector<std::string>{"hopper_roughness"});
    const CandidateResult& h = find_result(r, "hopper_roughness");
    EXPECT_EQ(h.rank, 1);
    EXPECT_TRUE(h.explains);
    EXPECT_GT(h.improvement, 0.0);
    ASSERT_FALSE(h.fitted.empty());
    EXPECT_GT(h.fitted[0], 0.55) << "the fit raises the hopper sliding friction";

    // The gain, held out: the flow-rate error and the misfit shrink on the case not fitted.
    bool saw_held_out = false;
    for (const CaseGain& g : h.gains) {
        if (!g.held_out) continue;
        saw_held_out = true;
        EXPECT_LT(std::abs(g.flow_relative_error_after), 0.5 * std::abs(g.flow_relative_error_before)) << g.case_name;
        EXPECT_LT(g.chi_square_after, g.chi_square_before) << g.case_name;
    }
    EXPECT_TRUE(saw_held_out);
    const nlohmann::json j = to_json(r);
    EXPECT_EQ(j.at("causes"), nlohmann::json::array({"hopper_roughness"}));
}
