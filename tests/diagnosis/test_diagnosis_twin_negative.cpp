// Negative control: "measured" data from the baseline model itself (other seeds). The diagnosis
// must answer "no significant discrepancy" and name no cause, and, the baseline agreeing at its
// agreement replicates, spend no run on the candidates.
#include <gtest/gtest.h>

#include "test_diagnosis_support.hpp"

using namespace granary::silo;
using namespace granary::diagnosis;
using namespace granary::diagnosis::test;

TEST(DiagnosisTwin, BaselineDataGiveNoSignificantDiscrepancy) {
    const TwinOutcome out = run_twin_experiment([](SiloCase&) {});
    const DiagnosisReport& r = out.report;
    EXPECT_EQ(r.verdict, Verdict::no_significant_discrepancy);
    EXPECT_TRUE(r.causes.empty());
    EXPECT_FALSE(r.baseline.discrepancy_significant);
    for (const CandidateResult& c : r.candidates) {
        EXPECT_FALSE(c.explains) << c.name;
        EXPECT_FALSE(c.evaluated) << c.name;
    }
    ASSERT_FALSE(r.decisions.empty());
    EXPECT_GE(r.decisions.front().replicates, DiagnosisOptions{}.agreement_replicates);
    ASSERT_EQ(r.stages.size(), 1u);
    EXPECT_EQ(r.stages.front().stage, "baseline");
    EXPECT_EQ(r.runs, r.stages.front().runs);
    EXPECT_EQ(r.runs - r.stages.front().jam_reruns, 2 * r.decisions.front().replicates)
        << "baseline runs only, one per mixture and replicate (and any jam's rerun)";
}
