// The time step against the Rayleigh time: one check, with one reason, for a study file and for
// a model built from a case that came from elsewhere.
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "silo/silo_model.hpp"
#include "silo/study.hpp"
#include "silo/time_step_check.hpp"

using namespace granary::silo;

TEST(TimeStepCheck, StudyFileAndModelRefuseAStepAboveTheRayleighTimeForTheSameReason) {
    SiloCase c = parse_study(nlohmann::json{{"name", "t"}}).cases.at(0);
    ASSERT_FALSE(time_step_beyond_rayleigh(c)) << "the default step resolves the default grains";
    EXPECT_NO_THROW(build_silo_model(c));

    c.run.time_step_s = 1e-3;   // above the coarse grains' Rayleigh time (about 7e-5 s)
    const auto why = time_step_beyond_rayleigh(c);
    ASSERT_TRUE(why);
    EXPECT_NE(why->find("Rayleigh time"), std::string::npos) << *why;
    EXPECT_NE(why->find("smallest coarse sphere"), std::string::npos) << *why;
    try {
        build_silo_model(c);
        FAIL() << "built a model whose step cannot resolve its contacts";
    } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()), "run.time_step_s: " + *why);
    }
    try {
        parse_study(nlohmann::json{{"name", "t"}, {"run", {{"time_step_s", 1e-3}}}});
        FAIL() << "accepted a study whose step cannot resolve its contacts";
    } catch (const StudyError& e) {
        EXPECT_EQ(e.field, "/run/time_step_s");
        EXPECT_EQ(e.reason, *why);
    }
}

TEST(TimeStepCheck, RayleighTimeIsTheSmallestSpheresOfTheSpecies) {
    const nlohmann::json binary = {{"name", "t"}, {"particles", {{"diameter_ratio", 2.0}, {"fines_fraction", 0.3}}}};
    const SiloCase c = parse_study(binary).cases.at(0);
    ASSERT_EQ(c.species.size(), 2u);
    EXPECT_LT(rayleigh_time_s(c.species[1]), rayleigh_time_s(c.species[0])) << "fines are smaller";
    SiloCase between = c;
    between.run.time_step_s = 0.5 * (rayleigh_time_s(c.species[0]) + rayleigh_time_s(c.species[1]));
    ASSERT_TRUE(time_step_beyond_rayleigh(between));
    EXPECT_NE(time_step_beyond_rayleigh(between)->find("smallest fines sphere"), std::string::npos);
}
