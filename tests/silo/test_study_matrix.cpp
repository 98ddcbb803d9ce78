// Matrix expansion, case names, replicate seeds, scaling, species and the particle estimate.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "silo/study.hpp"

using namespace granary::silo;
using nlohmann::json;

namespace {
std::vector<std::string> names_of(const Study& s) {
    std::vector<std::string> out;
    for (const SiloCase& c : s.cases) out.push_back(c.name + "#" + std::to_string(c.replicate));
    return out;
}

double sphere_mass(double d) { return 1348.0 * std::numbers::pi / 6 * d * d * d; }
}  // namespace

TEST(StudyMatrix, CartesianProductTimesReplicatesWithReadableNames) {
    const Study s = parse_study_text(R"({
        "name": "m", "particles": {"fill_mass_kg": 0.2},
        "matrix": {"fines_fraction": [0.1, 0.3, 0.5], "diameter_ratio": [2.16, 3]},
        "run": {"replicates": 2, "seed": 40}})");
    ASSERT_EQ(s.cases.size(), 2u * 3u * 2u);
    EXPECT_EQ(s.name, "m");
    // DR varies slowest, then fines, replicates fastest, whatever the key order in the file.
    const std::vector<std::string> expected{
        "dr2.16_f0.10#0", "dr2.16_f0.10#1", "dr2.16_f0.30#0", "dr2.16_f0.30#1", "dr2.16_f0.50#0",
        "dr2.16_f0.50#1", "dr3_f0.10#0",    "dr3_f0.10#1",    "dr3_f0.30#0",    "dr3_f0.30#1",
        "dr3_f0.50#0",    "dr3_f0.50#1"};
    EXPECT_EQ(names_of(s), expected);
    for (const SiloCase& c : s.cases) EXPECT_EQ(c.run.seed, 40u + static_cast<unsigned>(c.replicate));
    EXPECT_EQ(s.cases[8].diameter_ratio, 3);
    EXPECT_EQ(s.cases[8].fines_fraction, 0.3);
}

TEST(StudyMatrix, PointerAxesSetAnyFieldAndNameTheCase) {
    const Study s = parse_study_text(R"({
        "name": "p", "particles": {"diameter_ratio": 2.16, "fines_fraction": 0.3, "fill_mass_kg": 0.2},
        "matrix": {"/contact/coarse_hopper/rolling_friction": [0.6, 0.8], "fines_fraction": [0.1, 0.65]}})");
    ASSERT_EQ(s.cases.size(), 4u);
    EXPECT_EQ(s.cases[0].name, "dr2.16_f0.10_coarse_hopper.rolling_friction0.6");
    EXPECT_EQ(s.cases[3].name, "dr2.16_f0.65_coarse_hopper.rolling_friction0.8");
    EXPECT_EQ(s.cases[0].contact.coarse_hopper.rolling_friction, 0.6);
    EXPECT_EQ(s.cases[1].contact.coarse_hopper.rolling_friction, 0.8);
    EXPECT_EQ(s.cases[1].contact.fines_hopper.rolling_friction, 0.9);   // untouched: Test 15
    EXPECT_EQ(s.cases[3].fines_fraction, 0.65);
}

// Meshes are objects; their case names take the start of the hash (names become file names).
TEST(StudyMatrix, AMeshAxisNamesCasesByTheStartOfTheHash) {
    const std::string a(64, 'a'), b = "0123456789ab" + std::string(52, 'f');
    const Study s = parse_study_text(R"({"name": "m", "particles": {"fill_mass_kg": 0.2}, "matrix":
        {"/geometry/hopper_stl": [null, {"sha256": ")" + a + R"("}, {"sha256": ")" + b + R"(", "unit": "mm"}]}})");
    ASSERT_EQ(s.cases.size(), 3u);
    EXPECT_EQ(s.cases[0].name, "mono_geometry.hopper_stlnull");
    EXPECT_EQ(s.cases[1].name, "mono_geometry.hopper_stlaaaaaaaaaaaa");
    EXPECT_EQ(s.cases[2].name, "mono_geometry.hopper_stl0123456789ab");
    EXPECT_FALSE(s.cases[0].geometry.hopper_stl.has_value());
    EXPECT_EQ(s.cases[2].geometry.hopper_stl->unit, MeshUnit::mm);
}

TEST(StudyMatrix, NamedCasesKeepTheirNameAndGetTheMatrixAppended) {
    const Study s = parse_study_text(R"({
        "name": "n", "particles": {"fill_mass_kg": 0.2, "diameter_ratio": 3, "fines_fraction": 0.3},
        "cases": [{"name": "A", "particles": {"diameter_ratio": 2.16}}, {"name": "B"}]})");
    ASSERT_EQ(s.cases.size(), 2u);
    EXPECT_EQ(s.cases[0].name, "A");
    EXPECT_EQ(s.cases[0].diameter_ratio, 2.16);
    EXPECT_EQ(s.cases[1].diameter_ratio, 3);   // the overlay of A does not leak into B

    const Study m = parse_study_text(R"({
        "name": "n", "particles": {"fill_mass_kg": 0.2, "diameter_ratio": 3, "fines_fraction": 0.3},
        "cases": [{"name": "A"}, {"name": "B"}], "matrix": {"fines_fraction": [0.1, 0.3]}})");
    EXPECT_EQ(names_of(m), (std::vector<std::string>{"A_f0.10#0", "A_f0.30#0", "B_f0.10#0", "B_f0.30#0"}));
}

TEST(StudyMatrix, OneSpeciesWhenThereAreNoFines) {
    const Study s = parse_study_text(R"({"name": "o", "particles": {"fill_mass_kg": 0.5}})");
    ASSERT_EQ(s.cases.size(), 1u);
    const SiloCase& c = s.cases[0];
    EXPECT_EQ(c.name, "mono");
    EXPECT_EQ(c.diameter_ratio, 0);
    ASSERT_EQ(c.species.size(), 1u);
    EXPECT_EQ(c.species[0].name, "coarse");
    EXPECT_EQ(c.species[0].mass_fraction, 1.0);
    EXPECT_EQ(c.species[0].diameter_m, 0.00368);
}

TEST(StudyMatrix, BinarySpeciesFollowDiameterRatioAndFraction) {
    const Study s = parse_study_text(R"({"name": "b", "particles": {"diameter_ratio": 3,
        "fines_fraction": 0.65, "fill_mass_kg": 0.5, "coarse": {"distribution": "uniform_diameter",
        "diameter_min_m": 0.00336, "diameter_max_m": 0.004}},
        "materials": {"fines": {"density_kg_m3": 1400}}})");
    const SiloCase& c = s.cases.at(0);
    ASSERT_EQ(c.species.size(), 2u);
    EXPECT_EQ(c.species[0].distribution, SizeDistribution::uniform_diameter);
    EXPECT_EQ(c.species[0].diameter_max_m, 0.004);
    EXPECT_DOUBLE_EQ(c.species[0].mass_fraction, 0.35);
    EXPECT_EQ(c.species[1].name, "fines");
    EXPECT_DOUBLE_EQ(c.species[1].diameter_m, 0.00368 / 3);
    EXPECT_EQ(c.species[1].mass_fraction, 0.65);
    EXPECT_EQ(c.species[1].material.density_kg_m3, 1400);
    EXPECT_EQ(c.species[0].material.density_kg_m3, 1348);
}

TEST(StudyMatrix, ScaleShrinksTheFillAndOptionallyTheBinButNotTheOutlet) {
    const std::string base = R"({"name": "s", "particles": {"fill_mass_kg": 2.0}, "run": {"scale": 0.125)";
    const SiloCase mass_only = parse_study_text(base + "}}").cases.at(0);
    EXPECT_DOUBLE_EQ(mass_only.fill_mass_kg, 0.25);
    EXPECT_EQ(mass_only.scale, 0.125);
    EXPECT_EQ(mass_only.geometry.bin_diameter_m, 0.150);

    const SiloCase shrunk = parse_study_text(base + R"(, "scale_geometry": true}})").cases.at(0);
    EXPECT_TRUE(shrunk.scale_geometry);
    EXPECT_DOUBLE_EQ(shrunk.fill_mass_kg, 0.25);
    EXPECT_DOUBLE_EQ(shrunk.geometry.bin_diameter_m, 0.075);   // 0.125^(1/3) = 0.5
    EXPECT_DOUBLE_EQ(shrunk.geometry.bin_height_m, 0.2165 / 2);
    EXPECT_DOUBLE_EQ(shrunk.filling.region_radius_m, 0.025);
    EXPECT_DOUBLE_EQ(shrunk.filling.region_z_max_m, 0.15);
    EXPECT_EQ(shrunk.geometry.outlet_diameter_m, 0.029);
    EXPECT_EQ(shrunk.geometry.hopper_angle_deg, 35);
}

TEST(StudyMatrix, ParticleEstimateUsesMassFractionsAndMeanParticleMass) {
    SiloCase c;
    c.fill_mass_kg = 2.451;   // thesis case H: DR 3, 65 % fines
    c.species = {{"coarse", 0.00368, SizeDistribution::single, 0, 0, 0.35, {}},
                 {"fines", 0.00368 / 3, SizeDistribution::single, 0, 0, 0.65, {}}};
    const double expected = 2.451 * (0.35 / sphere_mass(0.00368) + 0.65 / sphere_mass(0.00368 / 3));
    EXPECT_EQ(estimated_particle_count(c), static_cast<long long>(expected));
    EXPECT_NEAR(estimated_particle_count(c), 1.25e6, 0.03e6);   // thesis-digest: about 1.25 million

    // A sieve cut: d uniform (by number) has mean d^3 = (a+b)(a^2+b^2)/4; d^3 uniform in
    // [a^3, b^3] (as dem::InsertionSpecies samples it) has (a^3+b^3)/2. Both lie between the ends.
    SiloCase cut;
    cut.fill_mass_kg = 1.0;
    cut.species = {{"coarse", 0.003, SizeDistribution::uniform_diameter, 0.002, 0.004, 1.0, {}}};
    const double a = 0.002, b = 0.004, k = 1348.0 * std::numbers::pi / 6;
    EXPECT_EQ(estimated_particle_count(cut), static_cast<long long>(1.0 / (k * (a + b) * (a * a + b * b) / 4)));
    cut.species[0].distribution = SizeDistribution::uniform_volume;
    EXPECT_EQ(estimated_particle_count(cut), static_cast<long long>(1.0 / (k * (a * a * a + b * b * b) / 2)));
    EXPECT_GT(estimated_particle_count(cut), static_cast<long long>(1.0 / sphere_mass(b)));
    EXPECT_LT(estimated_particle_count(cut), static_cast<long long>(1.0 / sphere_mass(a)));
}

TEST(StudyMatrix, SourceIsKeptAndNothingLeaksFromAFailedParse) {
    const json file = json::parse(R"({"name": "k", "particles": {"fill_mass_kg": 0.2}})");
    EXPECT_EQ(parse_study(file).source, file);
    Study kept = parse_study(file);
    try {
        kept = parse_study(json::parse(R"({"name": "k2", "matrix": {"diameter_ratio": [2, 0.5]},
                                          "particles": {"fines_fraction": 0.3}})"));
    } catch (const StudyError&) {
    }
    EXPECT_EQ(kept.name, "k");
    EXPECT_EQ(kept.cases.size(), 1u);
}

TEST(StudyMatrix, EachCaseKeepsTheValueEveryAxisGaveIt) {
    const Study s = parse_study_text(R"({
        "name": "v", "particles": {"fill_mass_kg": 0.2, "diameter_ratio": 3, "fines_fraction": 0.3},
        "cases": [{"name": "A"}, {"name": "B"}],
        "matrix": {"/contact/coarse_hopper/rolling_friction": [0.6, 0.8], "fines_fraction": [0.1, 0.3]},
        "run": {"replicates": 2}})");
    // Axes in case-name order (fines before the pointer axis), whatever the key order in the file.
    std::vector<std::string> pointers;
    for (const StudyAxis& a : s.axes) pointers.push_back(a.pointer);
    EXPECT_EQ(pointers,
              (std::vector<std::string>{"/particles/fines_fraction", "/contact/coarse_hopper/rolling_friction"}));
    ASSERT_EQ(s.axis_values.size(), s.cases.size());
    ASSERT_EQ(s.cases.size(), 2u * 2u * 2u * 2u);
    for (std::size_t i = 0; i < s.cases.size(); ++i) {
        ASSERT_EQ(s.axis_values[i].size(), 2u);
        EXPECT_EQ(s.axis_values[i][0].get<double>(), s.cases[i].fines_fraction) << s.cases[i].name;
    }
    EXPECT_EQ(s.cases[11].name, "B_f0.10_coarse_hopper.rolling_friction0.8");
    EXPECT_EQ(s.axis_values[11], (std::vector<json>{0.1, 0.8}));
    EXPECT_TRUE(parse_study_text(R"({"name": "plain", "particles": {"fill_mass_kg": 0.2}})").axis_values[0].empty());
}
