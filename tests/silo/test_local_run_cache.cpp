// The directory of finished runs in front of a local runner (silo/local_runner.hpp): a case run
// once is taken from the directory under the same engine build, and only then.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "silo/local_runner.hpp"

namespace granary::silo {
namespace {

namespace fs = std::filesystem;

class LocalRunCache : public ::testing::Test {
protected:
    LocalRunCache() : dir_(fs::temp_directory_path() / ("granary_run_cache_" + std::to_string(std::random_device{}()))) {}
    ~LocalRunCache() override { fs::remove_all(dir_); }

    // A runner that counts the cases it is handed and "measures" something of each case;
    // a case named "broken" fails.
    BatchRunner counting_runner() {
        return [this](const std::vector<SiloCase>& cases) {
            std::vector<SiloResult> out;
            for (const SiloCase& c : cases) {
                ++ran_;
                SiloResult r;
                r.case_name = c.name;
                r.replicate = c.replicate;
                r.flow.rate_kg_s = 0.1 * c.fill_mass_kg + 1e-3 * static_cast<double>(c.run.seed);
                r.flow.valid = c.name != "broken";
                r.porosity = 0.1 + 1.0 / 3.0;   // not exact in decimal: the round trip must be
                if (c.name == "broken") r.warnings.push_back(std::string(kRunFailedWarning) + "synthetic");
                out.push_back(r);
            }
            return out;
        };
    }
    static std::vector<SiloCase> cases(int n) {
        std::vector<SiloCase> out;
        for (int i = 0; i < n; ++i) {
            SiloCase c;
            c.name = "case" + std::to_string(i);
            c.fill_mass_kg = 0.05 * (i + 1);
            c.run.seed = 7;
            out.push_back(c);
        }
        return out;
    }

    fs::path dir_;
    int ran_ = 0;
};

TEST_F(LocalRunCache, ASecondBatchOfTheSameCasesRunsNothingAndGivesTheSameResults) {
    auto counts = std::make_shared<RunCacheCounts>();
    const BatchRunner runner = make_cached_runner(counting_runner(), dir_, counts, "build A");
    const std::vector<SiloResult> first = runner(cases(3));
    EXPECT_EQ(ran_, 3);
    const std::vector<SiloResult> second = runner(cases(3));
    EXPECT_EQ(ran_, 3);
    EXPECT_EQ(counts->reused, 3);
    EXPECT_EQ(counts->run, 3);
    ASSERT_EQ(second.size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(second[i].case_name, first[i].case_name);
        EXPECT_EQ(second[i].flow.rate_kg_s, first[i].flow.rate_kg_s);   // bit for bit
        EXPECT_EQ(second[i].porosity, first[i].porosity);
    }
    // A batch of old and new cases runs only the new one, and keeps the order.
    const std::vector<SiloResult> mixed = runner(cases(4));
    EXPECT_EQ(ran_, 4);
    EXPECT_EQ(mixed[3].case_name, "case3");
    EXPECT_EQ(mixed[1].flow.rate_kg_s, first[1].flow.rate_kg_s);
}

TEST_F(LocalRunCache, AChangedFieldASeedOrAnotherEngineBuildIsRunAgain) {
    make_cached_runner(counting_runner(), dir_, nullptr, "build A")(cases(1));
    std::vector<SiloCase> changed = cases(1);
    changed[0].geometry.hopper_angle_deg += 1.0;
    make_cached_runner(counting_runner(), dir_, nullptr, "build A")(changed);
    EXPECT_EQ(ran_, 2);
    std::vector<SiloCase> reseeded = cases(1);
    reseeded[0].run.seed = 8;
    make_cached_runner(counting_runner(), dir_, nullptr, "build A")(reseeded);
    EXPECT_EQ(ran_, 3);
    make_cached_runner(counting_runner(), dir_, nullptr, "build B")(cases(1));
    EXPECT_EQ(ran_, 4);
    make_cached_runner(counting_runner(), dir_, nullptr, "build A")(cases(1));   // still there
    EXPECT_EQ(ran_, 4);
}

TEST_F(LocalRunCache, AFailedRunIsNotKeptAndADamagedFileIsAMiss) {
    std::vector<SiloCase> broken = cases(1);
    broken[0].name = "broken";
    const BatchRunner runner = make_cached_runner(counting_runner(), dir_, nullptr, "build A");
    runner(broken);
    runner(broken);
    EXPECT_EQ(ran_, 2);
    runner(cases(1));
    ASSERT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator{}), 1);
    for (const auto& f : fs::directory_iterator(dir_)) std::ofstream(f.path()) << "{\"engine_build\": ";
    const std::vector<SiloResult> again = runner(cases(1));
    EXPECT_EQ(ran_, 4);
    EXPECT_TRUE(again[0].flow.valid);
    runner(cases(1));   // written afresh
    EXPECT_EQ(ran_, 4);
}

}  // namespace
}  // namespace granary::silo
