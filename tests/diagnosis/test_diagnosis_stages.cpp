// The stage runner: a jammed run is made again with other seeds, counted and said.
#include <set>

#include <gtest/gtest.h>

#include "diagnosis/stages.hpp"
#include "test_diagnosis_support.hpp"

using namespace granary::silo;
using namespace granary::diagnosis;
using granary::diagnosis::test::SyntheticEngine;
using granary::diagnosis::test::tiny_case;

namespace {

// The synthetic engine, jamming every run whose seed is in `jamming`.
DiagnosisRunner jamming_runner(std::set<std::uint64_t> jamming, std::vector<std::uint64_t>* seeds_run) {
    return [jamming, seeds_run](const std::vector<SiloCase>& cases) {
        std::vector<SiloResult> out;
        for (const SiloCase& c : cases) {
            seeds_run->push_back(c.run.seed);
            SiloResult r = SyntheticEngine{}(c);
            if (jamming.count(c.run.seed)) {
                r.jammed = true;
                r.flow.valid = false;
            }
            out.push_back(std::move(r));
        }
        return out;
    };
}

}  // namespace

TEST(DiagnosisStages, AJammedRunIsMadeAgainWithAnotherSeedAndSaysSo) {
    DiagnosisOptions opt;
    std::vector<std::uint64_t> seeds;
    const std::uint64_t first_rerun = jam_rerun_seed(2, 1);
    const DiagnosisRunner runner = jamming_runner({2, first_rerun}, &seeds);   // seed 2 and its first rerun jam
    const DiagnosisProgressFn progress;
    StageRunner stages{opt, runner, progress};
    const std::vector<SiloResult> got = stages.run(replicate({tiny_case("f0.20", 0.2)}, 3, 1), "baseline", "runs");

    ASSERT_EQ(got.size(), 3u);
    EXPECT_EQ(seeds, (std::vector<std::uint64_t>{1, 2, 3, first_rerun, jam_rerun_seed(2, 2)}));
    for (const SiloResult& r : got) EXPECT_FALSE(r.jammed) << "replicate " << r.replicate;
    EXPECT_EQ(got[1].replicate, 1) << "the rerun stands in for the replicate that jammed";
    EXPECT_NE(got[1].warnings.back().find("jammed"), std::string::npos) << got[1].warnings.back();
    ASSERT_EQ(stages.spent.size(), 1u);
    EXPECT_EQ(stages.spent[0].runs, 5);
    EXPECT_EQ(stages.spent[0].jam_reruns, 2);
    EXPECT_EQ(stages.runs_done, 5);
}

TEST(DiagnosisStages, AJamThatOutlastsItsRerunsIsKept) {
    DiagnosisOptions opt;
    opt.jam_reruns = 1;
    std::vector<std::uint64_t> seeds;
    const DiagnosisRunner runner = jamming_runner({1, jam_rerun_seed(1, 1)}, &seeds);
    const DiagnosisProgressFn progress;
    StageRunner stages{opt, runner, progress};
    const std::vector<SiloResult> got = stages.run(replicate({tiny_case("f0.20", 0.2)}, 1, 1), "fit", "runs");
    ASSERT_EQ(got.size(), 1u);
    EXPECT_TRUE(got[0].jammed);
    EXPECT_EQ(stages.spent[0].jam_reruns, 1);

    opt.jam_reruns = 0;
    seeds.clear();
    StageRunner none{opt, runner, progress};
    EXPECT_TRUE(none.run(replicate({tiny_case("f0.20", 0.2)}, 1, 1), "fit", "runs")[0].jammed);
    EXPECT_EQ(seeds, std::vector<std::uint64_t>{1});
}
