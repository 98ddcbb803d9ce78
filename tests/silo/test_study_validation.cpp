// Every kind of bad study input is refused with a StudyError naming the offending field.
#include <gtest/gtest.h>

#include <cmath>

#include "silo/case_json.hpp"
#include "silo/study.hpp"

using namespace granary::silo;
using nlohmann::json;

namespace {

// A small valid binary study (DR 3 fines: t_R = 2.4e-5 s at the default dt of 1e-5 s).
json valid_study() {
    return json::parse(R"({"name": "v", "particles": {"diameter_ratio": 3, "fines_fraction": 0.3,
                           "fill_mass_kg": 0.5}})");
}

json with(json study, const std::string& pointer, json value) {
    study[json::json_pointer(pointer)] = std::move(value);
    return study;
}

struct BadInput {
    std::string what;
    json study;
    std::string field;   // expected StudyError::field
};

void PrintTo(const BadInput& b, std::ostream* os) { *os << b.what; }

std::vector<BadInput> bad_inputs() {
    const json v = valid_study();
    const json one_species = with(with(v, "/particles/fines_fraction", 0), "/particles/diameter_ratio", 2);
    return {
        {"unknown top-level field", with(v, "/colour", "red"), "/colour"},
        {"unknown nested field", with(v, "/geometry/bin_diamter_m", 0.1), "/geometry/bin_diamter_m"},
        {"unknown field in a case entry", with(v, "/cases", json::parse(R"([{"name": "A"},
            {"name": "B", "run": {"sed": 3}}])")), "/cases/1/run/sed"},
        {"unknown matrix pointer", with(v, "/matrix", json::parse(R"({"/contact/nope": [1]})")),
         "/matrix/~1contact~1nope"},
        {"unknown matrix key", with(v, "/matrix", json::parse(R"({"fill": [1]})")), "/matrix/fill"},
        {"section not an object", with(v, "/geometry", 5), "/geometry"},
        {"string for a number", with(v, "/geometry/bin_diameter_m", "wide"), "/geometry/bin_diameter_m"},
        {"fraction for an integer", with(v, "/run/threads", 1.5), "/run/threads"},
        {"speed-skin cap below 1", with(v, "/run/speed_skin_cap", 0.99), "/run/speed_skin_cap"},
        {"speed-skin cap above 8", with(v, "/run/speed_skin_cap", 8.01), "/run/speed_skin_cap"},
        {"string for a bool", with(v, "/run/scale_geometry", "yes"), "/run/scale_geometry"},
        {"unknown rolling model", with(v, "/contact/rolling_model", "magic"), "/contact/rolling_model"},
        {"negative seed", with(v, "/run/seed", -1), "/run/seed"},
        {"missing name", [&] { json s = v; s.erase("name"); return s; }(), "/name"},
        {"unsafe name", with(v, "/name", "a/x"), "/name"},
        {"dot name", with(v, "/cases", json::parse(R"([{"name": ".."}])")), "/cases/0/name"},
        {"DR 0.5", with(v, "/particles/diameter_ratio", 0.5), "/particles/diameter_ratio"},
        {"DR exactly 1", with(v, "/particles/diameter_ratio", 1), "/particles/diameter_ratio"},
        {"DR 0.5 in the matrix", with(v, "/matrix/diameter_ratio", {2, 0.5}), "/matrix/diameter_ratio/1"},
        {"fines without DR", [&] { json s = v; s["particles"].erase("diameter_ratio"); return s; }(),
         "/particles/diameter_ratio"},
        {"fines fraction 1.3", with(v, "/particles/fines_fraction", 1.3), "/particles/fines_fraction"},
        {"fines fraction -0.1", with(v, "/particles/fines_fraction", -0.1), "/particles/fines_fraction"},
        {"fines fraction 1.3 in the matrix", with(v, "/matrix/fines_fraction", {0.1, 1.3}),
         "/matrix/fines_fraction/1"},
        {"Y too soft", with(v, "/materials/coarse/youngs_modulus_pa", 1e6), "/materials/coarse/youngs_modulus_pa"},
        {"Y too stiff", with(v, "/materials/wall/youngs_modulus_pa", 2e9), "/materials/wall/youngs_modulus_pa"},
        {"nu 0.6", with(v, "/materials/fines/poisson_ratio", 0.6), "/materials/fines/poisson_ratio"},
        {"nu negative", with(v, "/materials/coarse/poisson_ratio", -0.1), "/materials/coarse/poisson_ratio"},
        {"e 0.05 (open bound)", with(v, "/contact/coarse_coarse/restitution", 0.05),
         "/contact/coarse_coarse/restitution"},
        {"e 1.2", with(v, "/contact/fines_hopper/restitution", 1.2), "/contact/fines_hopper/restitution"},
        {"negative friction", with(v, "/contact/coarse_bin/sliding_friction", -0.1),
         "/contact/coarse_bin/sliding_friction"},
        {"zero time step", with(v, "/run/time_step_s", 0), "/run/time_step_s"},
        {"negative discharge time", with(v, "/run/max_discharge_time_s", -1), "/run/max_discharge_time_s"},
        {"zero settle time", with(v, "/run/max_settle_time_s", 0), "/run/max_settle_time_s"},
        {"time step above the fines' Rayleigh time", with(v, "/run/time_step_s", 3e-5), "/run/time_step_s"},
        {"time step above the coarse Rayleigh time", with(one_species, "/run/time_step_s", 1e-4),
         "/run/time_step_s"},
        {"time step above the Rayleigh time of a sieve cut's smallest grain",
         with(with(v, "/particles/fines", json::parse(R"({"distribution": "uniform_diameter",
              "diameter_min_m": 0.0005, "diameter_max_m": 0.0013})")), "/run/time_step_s", 1.5e-5),
         "/run/time_step_s"},
        {"outlet as wide as the bin", with(v, "/geometry/outlet_diameter_m", 0.15), "/geometry/outlet_diameter_m"},
        {"outlet wider than the shrunk bin",
         with(with(v, "/run/scale", 0.001), "/run/scale_geometry", true), "/geometry/outlet_diameter_m"},
        {"hopper angle 0", with(v, "/geometry/hopper_angle_deg", 0), "/geometry/hopper_angle_deg"},
        {"hopper angle 90", with(v, "/geometry/hopper_angle_deg", 90), "/geometry/hopper_angle_deg"},
        {"insertion region wider than the bin", with(v, "/filling/region_radius_m", 0.08),
         "/filling/region_radius_m"},
        {"insertion region upside down", with(v, "/filling/region_z_max_m", 0.01), "/filling/region_z_max_m"},
        {"fill mass 0", with(v, "/particles/fill_mass_kg", 0), "/particles/fill_mass_kg"},
        {"fill mass negative", with(v, "/particles/fill_mass_kg", -2), "/particles/fill_mass_kg"},
        {"too many particles", with(v, "/particles/fill_mass_kg", 30), "/particles/fill_mass_kg"},
        {"too many particles from a case entry",
         with(v, "/cases", json::parse(R"([{"name": "big", "particles": {"fill_mass_kg": 30}}])")),
         "/cases/0/particles/fill_mass_kg"},
        {"too many cases", with(with(v, "/matrix/fines_fraction", json::array({0.1, 0.2, 0.3, 0.4, 0.5})),
                                "/run/replicates", 201), "/matrix"},
        {"too many matrix points", with(v, "/matrix", json::parse(R"({"/run/seed":
             [1,2,3,4,5,6,7,8,9,10,11], "/run/threads": [1,2,3,4,5,6,7,8,9,10,11],
             "/run/segregation_samples": [1,2,3,4,5,6,7,8,9,10,11]})")), "/matrix"},
        {"too many replicates", with(v, "/run/replicates", 1001), "/run/replicates"},
        {"zero replicates", with(v, "/run/replicates", 0), "/run/replicates"},
        {"scale 0", with(v, "/run/scale", 0), "/run/scale"},
        {"scale above 1", with(v, "/run/scale", 1.5), "/run/scale"},
        {"STL with scale_geometry",
         with(with(with(v, "/run/scale", 0.5), "/run/scale_geometry", true), "/geometry/bin_stl",
              json{{"sha256", std::string(64, 'a')}}),
         "/run/scale_geometry"},
        // A mesh is content, never a host path: a path string would make a worker open it.
        {"STL given by a path", with(v, "/geometry/hopper_stl", "/etc/shadow"), "/geometry/hopper_stl"},
        {"STL given by an empty path", with(v, "/geometry/hopper_stl", ""), "/geometry/hopper_stl"},
        {"STL path in a case", with(v, "/cases", json::parse(R"([{"geometry": {"bin_stl": "/dev/zero"}}])")),
         "/cases/0/geometry/bin_stl"},
        {"STL path as a matrix value",
         with(v, "/matrix", json::parse(R"({"/geometry/bin_stl": [null, "/proc/self/environ"]})")),
         "/matrix/~1geometry~1bin_stl/1"},
        {"STL path object", with(v, "/geometry/bin_stl", json::parse(R"({"path": "bin.stl"})")),
         "/geometry/bin_stl/path"},
        {"STL hash not hex", with(v, "/geometry/bin_stl", json{{"sha256", std::string(64, 'g')}}),
         "/geometry/bin_stl/sha256"},
        {"STL hash missing", with(v, "/geometry/bin_stl", json{{"unit", "mm"}}), "/geometry/bin_stl/sha256"},
        {"STL unit unknown", with(v, "/geometry/bin_stl", json{{"sha256", std::string(64, 'a')}, {"unit", "in"}}),
         "/geometry/bin_stl/unit"},
        {"cut bounds with a single size", with(v, "/particles/coarse/diameter_min_m", 0.003),
         "/particles/coarse/diameter_min_m"},
        {"aspect ratio below 1", with(v, "/particles/coarse/aspect_ratio", 0.8), "/particles/coarse/aspect_ratio"},
        {"a row longer than its spheres reach", with(v, "/particles/fines/aspect_ratio", 2.5),
         "/particles/fines/aspect_ratio"},
        {"clump of one sphere", with(v, "/particles/coarse/clump_spheres", 1), "/particles/coarse/clump_spheres"},
        {"clump spheres not an integer", with(v, "/particles/coarse/clump_spheres", 2.5),
         "/particles/coarse/clump_spheres"},
        {"fines rows too small for the time step",
         with(with(v, "/particles/fines", json::parse(R"({"aspect_ratio": 3, "clump_spheres": 3})")), "/run/time_step_s",
              1.9e-5),
         "/run/time_step_s"},
        {"nominal diameter outside the cut", with(v, "/particles/coarse", json::parse(R"({"distribution":
             "uniform_diameter", "diameter_min_m": 0.001, "diameter_max_m": 0.002})")),
         "/particles/coarse/diameter_min_m"},
        {"fines nominal (coarse/DR) outside the cut", with(v, "/particles/fines", json::parse(R"({
             "distribution": "uniform_volume", "diameter_min_m": 0.00141, "diameter_max_m": 0.002})")),
         "/particles/fines/diameter_min_m"},
        {"fit window reversed", with(v, "/run/flow_fit_low", 0.9), "/run/flow_fit_high"},
        {"sampling faster than the time step", with(v, "/run/sample_interval_s", 1e-6), "/run/sample_interval_s"},
        {"duplicate case names", with(v, "/cases", json::parse(R"([{"name": "A"}, {"name": "A"}])")),
         "/cases/1/name"},
        {"empty matrix list", with(v, "/matrix/diameter_ratio", json::array()), "/matrix/diameter_ratio"},
        {"empty cases list", with(v, "/cases", json::array()), "/cases"},
        {"unknown format version", with(v, "/format_version", 2), "/format_version"},
        // Inputs that could never finish, or crash every worker that runs them.
        {"100000 threads", with(v, "/run/threads", 100000), "/run/threads"},
        {"1025 threads", with(v, "/run/threads", 1025), "/run/threads"},
        {"denormal time step", with(v, "/run/time_step_s", 4.9e-324), "/run/time_step_s"},
        {"time step below 1e-8 s", with(v, "/run/time_step_s", 9e-9), "/run/time_step_s"},
        {"huge discharge limit", with(v, "/run/max_discharge_time_s", 1.79e308), "/run/max_discharge_time_s"},
        {"huge fill limit", with(v, "/run/max_fill_time_s", 1.79e308), "/run/max_fill_time_s"},
        {"huge settle limit in a case entry",
         with(v, "/cases", json::parse(R"([{"name": "slow", "run": {"max_settle_time_s": 1e300}}])")),
         "/cases/0/run/max_settle_time_s"},
        {"jam time above 1000 s", with(v, "/run/jam_time_s", 1001), "/run/jam_time_s"},
        {"denormal fill mass", with(v, "/particles/fill_mass_kg", 4.9e-324), "/particles/fill_mass_kg"},
        {"fill of less than one particle", with(v, "/particles/fill_mass_kg", 1e-6), "/particles/fill_mass_kg"},
        {"fill mass above 1000 kg", with(v, "/particles/fill_mass_kg", 1001), "/particles/fill_mass_kg"},
        {"seed above 2^63 - 1", with(v, "/run/seed", 18446744073709551615ULL), "/run/seed"},
        {"a replicate's seed above 2^63 - 1",
         with(with(v, "/run/seed", 9223372036854775807ULL), "/run/replicates", 2), "/run/seed"},
        {"a million segregation samples", with(v, "/run/segregation_samples", 1000000), "/run/segregation_samples"},
        {"snapshots faster than the samples", with(v, "/run/vtk_interval_s", 1e-5), "/run/vtk_interval_s"},
        {"slices shorter than the samples", with(v, "/run/segregation_slice_s", 1e-5), "/run/segregation_slice_s"},
        {"more than a million samples", with(with(v, "/run/time_step_s", 1e-6), "/run/sample_interval_s", 1e-5),
         "/run/sample_interval_s"},
    };
}

class BadStudy : public testing::TestWithParam<BadInput> {};

}  // namespace

TEST_P(BadStudy, IsRefusedNamingTheField) {
    const BadInput& b = GetParam();
    try {
        parse_study(b.study);
        FAIL() << "accepted: " << b.study.dump();
    } catch (const StudyError& e) {
        EXPECT_EQ(e.field, b.field) << e.what();
        EXPECT_FALSE(e.reason.empty());
    }
}

INSTANTIATE_TEST_SUITE_P(Study, BadStudy, testing::ValuesIn(bad_inputs()));

TEST(StudyValidation, TheBaseStudyOfTheBadInputsIsValid) {
    // Otherwise every refusal above could be for the wrong reason.
    EXPECT_EQ(parse_study(valid_study()).cases.size(), 1u);
    EXPECT_NO_THROW(parse_study(with(valid_study(), "/run/time_step_s", 2e-5)));   // just under t_R
}

// Both ends of the speed-skin cap are allowed (1: no speed skins), and reach the case.
TEST(StudyValidation, SpeedSkinCapTakesOneToEightBothIncluded) {
    for (double cap : {1.0, 8.0})
        EXPECT_EQ(parse_study(with(valid_study(), "/run/speed_skin_cap", cap)).cases.at(0).run.speed_skin_cap, cap);
}

TEST(StudyValidation, GrainShapeReachesTheCasesAndTheParticleEstimate) {
    const json rods = with(with(valid_study(), "/particles/coarse", json::parse(R"({"aspect_ratio": 2.5,
                                                                                   "clump_spheres": 3})")),
                           "/particles/fines/aspect_ratio", 1.5);
    const Study s = parse_study(rods);
    ASSERT_EQ(s.cases.size(), 1u);
    const SiloCase& c = s.cases[0];
    EXPECT_EQ(c.species[0].aspect_ratio, 2.5);
    EXPECT_EQ(c.species[0].clump_spheres, 3);
    EXPECT_EQ(c.species[1].aspect_ratio, 1.5);
    EXPECT_EQ(c.species[1].clump_spheres, 2);
    // Grains weigh the same, so the grain counts are unchanged, but the spheres the engine
    // holds (and the memory limit counts) are their members.
    const SiloCase spheres = parse_study(valid_study()).cases[0];
    const double coarse = spheres.fill_mass_kg * 0.7 / (1348 * 3.14159265358979 / 6 * std::pow(0.00368, 3));
    const double fines = spheres.fill_mass_kg * 0.3 / (1348 * 3.14159265358979 / 6 * std::pow(0.00368 / 3, 3));
    EXPECT_NEAR(static_cast<double>(estimated_particle_count(c)), 3 * coarse + 2 * fines, 2.0);
    EXPECT_NEAR(static_cast<double>(estimated_particle_count(spheres)), coarse + fines, 2.0);
}

TEST(StudyValidation, MalformedJsonIsRefusedAtTheRoot) {
    try {
        parse_study_text(R"({"name": "x", "run": {)");
        FAIL();
    } catch (const StudyError& e) {
        EXPECT_EQ(e.field, "/");
        EXPECT_EQ(e.reason.rfind("malformed JSON: ", 0), 0u) << e.reason;
    }
}

TEST(StudyValidation, ANonObjectIsRefused) {
    EXPECT_THROW(parse_study_text("[1, 2]"), StudyError);
}

TEST(StudyValidation, ReasonsSayWhatIsWrong) {
    try {
        parse_study(with(valid_study(), "/materials/fines/poisson_ratio", 0.6));
        FAIL();
    } catch (const StudyError& e) {
        EXPECT_NE(e.reason.find("0.6"), std::string::npos) << e.reason;
        EXPECT_NE(e.reason.find("[0, 0.5]"), std::string::npos) << e.reason;
    }
    try {
        parse_study(with(valid_study(), "/run/time_step_s", 3e-5));
        FAIL();
    } catch (const StudyError& e) {
        EXPECT_NE(e.reason.find("Rayleigh"), std::string::npos) << e.reason;
        EXPECT_NE(e.reason.find("fines"), std::string::npos) << e.reason;
    }
}

TEST(StudyValidation, TheLargestSeedIsKeptExactly) {
    const std::uint64_t largest = 9223372036854775807ULL;   // 2^63 - 1
    const Study s = parse_study(with(valid_study(), "/run/seed", largest));
    ASSERT_EQ(s.cases.size(), 1u);
    EXPECT_EQ(s.cases[0].run.seed, largest);
    EXPECT_EQ(case_from_json(case_to_json(s.cases[0])).run.seed, largest);
}

TEST(StudyValidation, ThreadsUpTo1024AreAccepted) {
    EXPECT_EQ(parse_study(with(valid_study(), "/run/threads", 1024)).cases[0].run.threads, 1024);
}

TEST(StudyCost, IsParticlesTimesTheStepsTheTimeLimitsAllow) {
    const SiloCase c = parse_study(valid_study()).cases[0];
    const CaseCost cost = estimated_cost(c);
    EXPECT_EQ(cost.particles, estimated_particle_count(c));
    EXPECT_GT(cost.particles, 1000);
    const double steps = (c.run.max_fill_time_s + c.run.max_settle_time_s + c.run.max_discharge_time_s) / c.run.time_step_s;
    EXPECT_DOUBLE_EQ(cost.steps, steps);
    EXPECT_DOUBLE_EQ(cost.particle_steps, steps * static_cast<double>(cost.particles));
}

TEST(StudyCost, ACaseOverTheLimitIsRefusedNamingItsLongestPhaseLimit) {
    const json v = valid_study();
    const double cost = estimated_cost(parse_study(v).cases[0]).particle_steps;
    EXPECT_NO_THROW(parse_study(v, {cost}));   // at the limit is allowed
    EXPECT_NO_THROW(parse_study(v, {}));       // no limit: a stored study re-read
    try {
        parse_study(v, {cost / 2});
        FAIL() << "accepted a case over the cost limit";
    } catch (const StudyError& e) {
        EXPECT_EQ(e.field, "/run/max_discharge_time_s");
        EXPECT_NE(e.reason.find("particle-steps"), std::string::npos) << e.reason;
        EXPECT_NE(e.reason.find("max_particle_steps"), std::string::npos) << e.reason;
    }
    // Where a case entry set the longest limit, the pointer leads there.
    json entry = with(v, "/cases", json::parse(R"([{"name": "short"}, {"name": "long", "run": {"max_fill_time_s": 900}}])"));
    try {
        parse_study(entry, {cost * 2});
        FAIL() << "accepted a case over the cost limit";
    } catch (const StudyError& e) {
        EXPECT_EQ(e.field, "/cases/1/run/max_fill_time_s") << e.reason;
        EXPECT_NE(e.reason.find("case long"), std::string::npos) << e.reason;
    }
}
