// Twin experiment: "measured" data from the engine filled the lab way, in three batches poured one
// after another through a narrow region on the axis (radius 0.2 x the bin radius), which the
// analysis is not told; the diagnosis of the baseline model (one stream from a wide region) must
// name lab_filling first and show a positive held-out gain.
//
// Why this effect is detectable at the tiny scale: pouring on the axis builds a heap that sorts
// the fill (fines into its core, coarse rolling to the wall), so the discharge carries more fines
// in its first half and loses its final rise of fines; the flow rate hardly changes (a rough
// hopper, the cause of the other twin test, slows it by a quarter and raises the final rise).
//
// What the tiny scale cannot do reliably: tell batch filling from a size spread within the sieve
// cuts (or a stiffer fines-coarse rolling resistance), which also flatten the final rise. With
// ~1100-1500 particles a trolley sample scatters by ~0.2 in phi_F/phi_F0 from seed to seed, and
// the two best candidates end up 1.5-3 noise units apart depending on the seeds. So the test
// accepts either "cause: lab_filling" or "cannot tell apart: lab_filling or X" with X a
// curve-shape candidate, and requires lab_filling to be ranked first.
#include <algorithm>

#include <gtest/gtest.h>

#include "test_diagnosis_support.hpp"

using namespace granary::silo;
using namespace granary::diagnosis;
using namespace granary::diagnosis::test;

TEST(DiagnosisTwin, NamesHiddenBatchFilling) {
    const TwinOutcome out = run_twin_experiment([](SiloCase& c) {
        c.filling.protocol = FillingProtocol::batches;   // batch_count = 3 (tiny_case)
        c.filling.region_radius_m = 0.2 * 0.5 * c.geometry.bin_diameter_m;
    });
    const DiagnosisReport& r = out.report;

    EXPECT_TRUE(r.baseline.discrepancy_significant);
    ASSERT_TRUE(r.verdict == Verdict::cause_named || r.verdict == Verdict::cannot_tell_apart) << verdict_name(r.verdict);
    ASSERT_FALSE(r.causes.empty());
    EXPECT_EQ(r.causes.front(), "lab_filling");
    if (r.verdict == Verdict::cannot_tell_apart) {
        ASSERT_EQ(r.causes.size(), 2u);
        EXPECT_TRUE(r.causes[1] == "size_spread" || r.causes[1] == "pair_rolling" || r.causes[1] == "particle_shape")
            << r.causes[1];
    }
    EXPECT_EQ(std::count(r.causes.begin(), r.causes.end(), "hopper_roughness"), 0);

    const CandidateResult& f = find_result(r, "lab_filling");
    EXPECT_EQ(f.rank, 1);
    EXPECT_TRUE(f.explains);
    EXPECT_GT(f.improvement, 0.0);
    EXPECT_LT(f.fitted[0], 0.6) << "the fit finds a narrow pour region";

    bool saw_held_out = false;
    for (const CaseGain& g : f.gains) {
        if (!g.held_out) continue;
        saw_held_out = true;
        EXPECT_TRUE(g.has_fines_ratio);
        EXPECT_LT(g.rmse_after, g.rmse_before) << g.case_name;
        EXPECT_LT(g.nrmse_after, g.nrmse_before) << g.case_name;
        EXPECT_LT(g.chi_square_after, g.chi_square_before) << g.case_name;
    }
    EXPECT_TRUE(saw_held_out);
}
