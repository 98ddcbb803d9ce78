// Case and result payloads survive a JSON round trip exactly, every field included.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "silo/case_json.hpp"
#include "silo/result_json.hpp"
#include "silo/study.hpp"

using namespace granary::silo;
using nlohmann::json;

namespace {

// Every field moved off its default, with values that do not survive a float/decimal shortcut.
SiloCase every_field_changed() {
    SiloCase c;
    c.name = "dr3_f0.30";
    c.diameter_ratio = 3.0000000000000004;
    c.fines_fraction = 0.1 + 0.2;
    c.replicate = 4;
    c.scale = 0.02;
    c.scale_geometry = true;
    c.fill_mass_kg = 0.04562;
    c.geometry = {0.1, 0.2, 40.0, 0.031, MeshRef{std::string(64, 'b'), MeshUnit::mm, nullptr},
                  MeshRef{std::string(64, 'd'), MeshUnit::m, nullptr}};
    c.contact.rolling_model = RollingModel::epsd;
    c.contact.epsd_viscous_damping = 0.3;
    c.contact.coarse_coarse = {0.51, 0.41, 0.31};
    c.contact.coarse_fines = {0.52, 0.42, 0.32};
    c.contact.fines_fines = {0.53, 0.43, 0.33};
    c.contact.coarse_bin = {0.54, 0.44, 0.34};
    c.contact.fines_bin = {0.55, 0.45, 0.35};
    c.contact.coarse_hopper = {0.56, 0.46, 0.36};
    c.contact.fines_hopper = {0.57, 0.47, 0.37};
    c.contact.wall_material = {7e8, 0.3, 7800};
    c.species = {{"coarse", 0.00368, SizeDistribution::uniform_diameter, 0.00336, 0.004, 0.7, {3e7, 0.26, 1349}, 1.7, 2},
                 {"fines", 0.0012266666666666667, SizeDistribution::uniform_volume, 0.001, 0.00141, 0.3,
                  {4e7, 0.27, 1350}, 2.5, 3}};
    c.filling = {FillingProtocol::batches, 0.04, 0.06, 0.25, 250000.0, 100, -0.5, 17};
    c.run = {2e-6, 0.3, 2e-9, 5.0, 2.0, 20.0, 0.7, 2e-3, 15, 0.05, 0.1, 0.9, 0.01, 3, 4, 6.5,
             std::numeric_limits<std::uint64_t>::max() - 1};
    return c;
}

void expect_same(const MaterialSpec& a, const MaterialSpec& b) {
    EXPECT_EQ(a.youngs_modulus_pa, b.youngs_modulus_pa);
    EXPECT_EQ(a.poisson_ratio, b.poisson_ratio);
    EXPECT_EQ(a.density_kg_m3, b.density_kg_m3);
}

void expect_same(const PairSpec& a, const PairSpec& b) {
    EXPECT_EQ(a.restitution, b.restitution);
    EXPECT_EQ(a.sliding_friction, b.sliding_friction);
    EXPECT_EQ(a.rolling_friction, b.rolling_friction);
}

void expect_same(const SiloCase& a, const SiloCase& b) {
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.diameter_ratio, b.diameter_ratio);
    EXPECT_EQ(a.fines_fraction, b.fines_fraction);
    EXPECT_EQ(a.replicate, b.replicate);
    EXPECT_EQ(a.scale, b.scale);
    EXPECT_EQ(a.scale_geometry, b.scale_geometry);
    EXPECT_EQ(a.fill_mass_kg, b.fill_mass_kg);
    EXPECT_EQ(a.geometry.bin_diameter_m, b.geometry.bin_diameter_m);
    EXPECT_EQ(a.geometry.bin_height_m, b.geometry.bin_height_m);
    EXPECT_EQ(a.geometry.hopper_angle_deg, b.geometry.hopper_angle_deg);
    EXPECT_EQ(a.geometry.outlet_diameter_m, b.geometry.outlet_diameter_m);
    EXPECT_EQ(a.geometry.bin_stl, b.geometry.bin_stl);
    EXPECT_EQ(a.geometry.hopper_stl, b.geometry.hopper_stl);
    EXPECT_EQ(a.contact.rolling_model, b.contact.rolling_model);
    EXPECT_EQ(a.contact.epsd_viscous_damping, b.contact.epsd_viscous_damping);
    expect_same(a.contact.coarse_coarse, b.contact.coarse_coarse);
    expect_same(a.contact.coarse_fines, b.contact.coarse_fines);
    expect_same(a.contact.fines_fines, b.contact.fines_fines);
    expect_same(a.contact.coarse_bin, b.contact.coarse_bin);
    expect_same(a.contact.fines_bin, b.contact.fines_bin);
    expect_same(a.contact.coarse_hopper, b.contact.coarse_hopper);
    expect_same(a.contact.fines_hopper, b.contact.fines_hopper);
    expect_same(a.contact.wall_material, b.contact.wall_material);
    ASSERT_EQ(a.species.size(), b.species.size());
    for (std::size_t i = 0; i < a.species.size(); ++i) {
        const SpeciesSpec &x = a.species[i], &y = b.species[i];
        EXPECT_EQ(x.name, y.name);
        EXPECT_EQ(x.diameter_m, y.diameter_m);
        EXPECT_EQ(x.distribution, y.distribution);
        EXPECT_EQ(x.diameter_min_m, y.diameter_min_m);
        EXPECT_EQ(x.diameter_max_m, y.diameter_max_m);
        EXPECT_EQ(x.mass_fraction, y.mass_fraction);
        EXPECT_EQ(x.aspect_ratio, y.aspect_ratio);
        EXPECT_EQ(x.clump_spheres, y.clump_spheres);
        expect_same(x.material, y.material);
    }
    const FillingSpec &f = a.filling, &g = b.filling;
    EXPECT_EQ(f.protocol, g.protocol);
    EXPECT_EQ(f.region_radius_m, g.region_radius_m);
    EXPECT_EQ(f.region_z_min_m, g.region_z_min_m);
    EXPECT_EQ(f.region_z_max_m, g.region_z_max_m);
    EXPECT_EQ(f.insertion_rate_per_s, g.insertion_rate_per_s);
    EXPECT_EQ(f.insert_every_steps, g.insert_every_steps);
    EXPECT_EQ(f.initial_velocity_z_m_s, g.initial_velocity_z_m_s);
    EXPECT_EQ(f.batch_count, g.batch_count);
    const RunControl &r = a.run, &s = b.run;
    EXPECT_EQ(r.time_step_s, s.time_step_s);
    EXPECT_EQ(r.max_time_step_fraction_of_rayleigh, s.max_time_step_fraction_of_rayleigh);
    EXPECT_EQ(r.settle_kinetic_energy_per_particle_j, s.settle_kinetic_energy_per_particle_j);
    EXPECT_EQ(r.max_fill_time_s, s.max_fill_time_s);
    EXPECT_EQ(r.max_settle_time_s, s.max_settle_time_s);
    EXPECT_EQ(r.max_discharge_time_s, s.max_discharge_time_s);
    EXPECT_EQ(r.jam_time_s, s.jam_time_s);
    EXPECT_EQ(r.sample_interval_s, s.sample_interval_s);
    EXPECT_EQ(r.segregation_samples, s.segregation_samples);
    EXPECT_EQ(r.segregation_slice_s, s.segregation_slice_s);
    EXPECT_EQ(r.flow_fit_low, s.flow_fit_low);
    EXPECT_EQ(r.flow_fit_high, s.flow_fit_high);
    EXPECT_EQ(r.vtk_interval_s, s.vtk_interval_s);
    EXPECT_EQ(r.threads, s.threads);
    EXPECT_EQ(r.force_lanes, s.force_lanes);
    EXPECT_EQ(r.speed_skin_cap, s.speed_skin_cap);
    EXPECT_EQ(r.seed, s.seed);
}

SiloResult every_result_field_set() {
    SiloResult r;
    r.case_name = "H";
    r.replicate = 2;
    r.scale = 0.02;
    r.fill = {{"coarse", 0.857, 0.8569, 24360}, {"fines", 1.594, 1.5938, 1223456}};
    r.particle_count = 1247816;
    r.fill_time_s = 1.23;
    r.settle_time_s = 0.45;
    r.discharge_time_s = 21.7;
    r.jammed = true;
    r.mass_left_kg = 0.012;
    r.porosity = 0.4565;
    r.bulk_density_kg_m3 = 733.1;
    r.flow = {0.109, -0.01, 0.9991, 1.5, 13.25, true};
    r.beverloo_kg_s = 0.112;
    r.arteaga_tuzun_limit = 4.0 / 7.0;
    r.series = {{0.0, {0.0, 0.0}, {0.857, 1.594}, 1247816}, {1e-3, {1e-4, 3e-4}, {0.8569, 1.5937}, 1247700}};
    r.segregation = {{0.1, 0.7, 1.07, 0.05}, {0.12, 0.6, 0.92, 0.1}};
    r.steps = 3250000;
    r.wall_seconds = 5123.5;
    r.warnings = {"time step is 41 % of the Rayleigh time", "second"};
    return r;
}

}  // namespace

TEST(StudyPayload, StructLayoutsAreTheOnesThisTestCovers) {
    // A new field in silo_case.hpp / silo_result.hpp must be added to the tables in
    // study_payload.cpp and to the helpers above; this fails as a reminder.
    EXPECT_EQ(sizeof(SiloGeometry), 4 * sizeof(double) + 2 * sizeof(std::optional<MeshRef>));
    EXPECT_EQ(sizeof(MeshRef), sizeof(std::string) + 8 + sizeof(MeshRef::triangles));   // the payload: hash, unit
    EXPECT_EQ(sizeof(RunControl), 128u);   // x86-64 layouts
    EXPECT_EQ(sizeof(FillingSpec), 64u);
    EXPECT_EQ(sizeof(ContactSpec), 8 + 8 + 7 * sizeof(PairSpec) + sizeof(MaterialSpec));
    EXPECT_EQ(sizeof(SpeciesSpec), sizeof(std::string) + 8 + 8 + 8 + 8 + 8 + sizeof(MaterialSpec) + 8 + 8);
}

TEST(StudyPayload, DefaultCaseRoundTrips) {
    const SiloCase c;
    expect_same(case_from_json(case_to_json(c)), c);
}

TEST(StudyPayload, EveryCaseFieldRoundTripsExactly) {
    const SiloCase c = every_field_changed();
    const json j = case_to_json(c);
    expect_same(case_from_json(j), c);
    // Through text too (the queue stores the dump).
    expect_same(case_from_json(json::parse(j.dump())), c);
    EXPECT_EQ(j["contact"]["rolling_model"], "epsd");
    EXPECT_EQ(j["species"][1]["distribution"], "uniform_volume");
    EXPECT_EQ(j["run"]["seed"].get<std::uint64_t>(), std::numeric_limits<std::uint64_t>::max() - 1);
}

TEST(StudyPayload, AbsentStlIsNullAndComesBackAbsent) {
    SiloCase c;
    c.geometry.hopper_stl = MeshRef{std::string(64, 'c'), MeshUnit::mm, nullptr};
    const json j = case_to_json(c);
    EXPECT_TRUE(j["geometry"]["bin_stl"].is_null());
    EXPECT_EQ(j["geometry"]["hopper_stl"], json::parse(R"({"sha256": ")" + std::string(64, 'c') + R"(", "unit": "mm"})"));
    const SiloCase back = case_from_json(j);
    EXPECT_FALSE(back.geometry.bin_stl.has_value());
    EXPECT_EQ(back.geometry.hopper_stl, c.geometry.hopper_stl);
}

TEST(StudyPayload, CaseFromJsonRejectsUnknownFieldsAndWrongTypes) {
    json j = case_to_json(every_field_changed());
    j["geometry"]["colour"] = "red";
    try {
        case_from_json(j);
        FAIL() << "accepted an unknown field";
    } catch (const StudyError& e) {
        EXPECT_EQ(e.field, "/geometry/colour");
    }
    j = case_to_json(every_field_changed());
    j["species"][1]["mass_fraction"] = "0.3";
    try {
        case_from_json(j);
        FAIL() << "accepted a string for a number";
    } catch (const StudyError& e) {
        EXPECT_EQ(e.field, "/species/1/mass_fraction");
    }
}

TEST(StudyPayload, EveryResultFieldRoundTripsExactly) {
    const SiloResult r = every_result_field_set();
    const SiloResult b = result_from_json(json::parse(result_to_json(r).dump()));
    EXPECT_EQ(b.case_name, r.case_name);
    EXPECT_EQ(b.replicate, r.replicate);
    EXPECT_EQ(b.scale, r.scale);
    ASSERT_EQ(b.fill.size(), 2u);
    EXPECT_EQ(b.fill[1].name, "fines");
    EXPECT_EQ(b.fill[1].target_kg, 1.594);
    EXPECT_EQ(b.fill[1].achieved_kg, 1.5938);
    EXPECT_EQ(b.fill[1].count, 1223456);
    EXPECT_EQ(b.particle_count, r.particle_count);
    EXPECT_EQ(b.fill_time_s, r.fill_time_s);
    EXPECT_EQ(b.settle_time_s, r.settle_time_s);
    EXPECT_EQ(b.discharge_time_s, r.discharge_time_s);
    EXPECT_EQ(b.jammed, r.jammed);
    EXPECT_EQ(b.mass_left_kg, r.mass_left_kg);
    EXPECT_EQ(b.porosity, r.porosity);
    EXPECT_EQ(b.bulk_density_kg_m3, r.bulk_density_kg_m3);
    EXPECT_EQ(b.flow.rate_kg_s, r.flow.rate_kg_s);
    EXPECT_EQ(b.flow.intercept_kg, r.flow.intercept_kg);
    EXPECT_EQ(b.flow.r_squared, r.flow.r_squared);
    EXPECT_EQ(b.flow.window_start_s, r.flow.window_start_s);
    EXPECT_EQ(b.flow.window_end_s, r.flow.window_end_s);
    EXPECT_EQ(b.flow.valid, r.flow.valid);
    EXPECT_EQ(b.beverloo_kg_s, r.beverloo_kg_s);
    EXPECT_EQ(b.arteaga_tuzun_limit, r.arteaga_tuzun_limit);
    ASSERT_EQ(b.series.size(), 2u);
    EXPECT_EQ(b.series[1].time_s, 1e-3);
    EXPECT_EQ(b.series[1].discharged_kg, r.series[1].discharged_kg);
    EXPECT_EQ(b.series[1].inside_kg, r.series[1].inside_kg);
    EXPECT_EQ(b.series[1].particles_inside, 1247700);
    ASSERT_EQ(b.segregation.size(), 2u);
    EXPECT_EQ(b.segregation[1].mass_kg, 0.12);
    EXPECT_EQ(b.segregation[1].fines_fraction, 0.6);
    EXPECT_EQ(b.segregation[1].fines_ratio, 0.92);
    EXPECT_EQ(b.segregation[1].cumulative_mass_ratio, 0.1);
    EXPECT_EQ(b.steps, r.steps);
    EXPECT_EQ(b.wall_seconds, r.wall_seconds);
    EXPECT_EQ(b.warnings, r.warnings);
}

TEST(StudyPayload, NonFiniteResultNumbersSurvive) {
    SiloResult r;
    r.flow.r_squared = std::numeric_limits<double>::quiet_NaN();
    r.beverloo_kg_s = std::numeric_limits<double>::infinity();
    r.mass_left_kg = -std::numeric_limits<double>::infinity();
    const json j = json::parse(result_to_json(r).dump());   // must still be valid JSON
    const SiloResult b = result_from_json(j);
    EXPECT_TRUE(std::isnan(b.flow.r_squared));
    EXPECT_EQ(b.beverloo_kg_s, std::numeric_limits<double>::infinity());
    EXPECT_EQ(b.mass_left_kg, -std::numeric_limits<double>::infinity());
}

TEST(StudyPayload, ParsedStudyCasesRoundTrip) {
    const Study s = parse_study_text(R"({"name": "t", "matrix": {"diameter_ratio": [2.16, 3],
        "fines_fraction": [0.1]}, "particles": {"fill_mass_kg": 0.3}, "run": {"replicates": 2}})");
    ASSERT_EQ(s.cases.size(), 4u);
    for (const SiloCase& c : s.cases) expect_same(case_from_json(case_to_json(c)), c);
}

// A stored or posted result missing a field would read as zeros: it is refused, by name.
TEST(StudyPayload, AResultMissingAFieldIsRefusedByName) {
    SiloResult r;
    r.fill.push_back({"coarse", 0.1, 0.1, 3});
    r.series.push_back({0.0, {0.0}, {0.1}, 3});
    const json full = json::parse(result_to_json(r).dump());
    EXPECT_NO_THROW(result_from_json(full));
    auto refused_at = [](const json& j) {
        try {
            result_from_json(j);
        } catch (const StudyError& e) {
            return e.field;
        }
        return std::string("accepted");
    };
    EXPECT_EQ(refused_at(json::object()), "/case_name");
    for (const char* pointer : {"/flow/r_squared", "/porosity", "/fill/0/count", "/series/0/inside_kg"}) {
        json j = full;
        const json::json_pointer p(pointer);
        j[p.parent_pointer()].erase(p.back());
        EXPECT_EQ(refused_at(j), pointer);
    }
}
