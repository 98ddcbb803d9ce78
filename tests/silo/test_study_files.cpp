// The shipped study files parse into the cases they promise, and the format documentation
// (schema/) names every field the parser accepts.
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "silo/study.hpp"

using namespace granary::silo;
using nlohmann::json;

namespace {
std::string read_text(const std::string& relative) {
    std::ifstream in(std::string(GRANARY_SOURCE_DIR) + "/" + relative);
    EXPECT_TRUE(in.good()) << relative;
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

Study study_file(const std::string& name) { return parse_study_text(read_text("studies/" + name)); }

const SiloCase& named(const Study& s, const std::string& name) {
    for (const SiloCase& c : s.cases)
        if (c.name == name) return c;
    throw std::runtime_error("no case " + name);
}
}  // namespace

TEST(StudyFiles, ThesisHasTheEightMixturesOfTable7) {
    const Study s = study_file("thesis.json");
    ASSERT_EQ(s.cases.size(), 8u);
    struct Row { const char* name; double dr, fines, fill_kg; };
    const Row table[] = {{"A", 2.16, 0.10, 2.279}, {"B", 2.16, 0.30, 2.244}, {"C", 2.16, 0.50, 2.274},
                         {"D", 2.16, 0.65, 2.269}, {"E", 3, 0.10, 2.277},    {"F", 3, 0.30, 2.281},
                         {"G", 3, 0.50, 2.280},    {"H", 3, 0.65, 2.451}};
    for (std::size_t i = 0; i < 8; ++i) {
        const SiloCase& c = s.cases[i];
        SCOPED_TRACE(c.name);
        EXPECT_EQ(c.name, table[i].name);
        EXPECT_EQ(c.diameter_ratio, table[i].dr);
        EXPECT_EQ(c.fines_fraction, table[i].fines);
        EXPECT_EQ(c.fill_mass_kg, table[i].fill_kg);
        EXPECT_EQ(c.scale, 1.0);
        ASSERT_EQ(c.species.size(), 2u);
        EXPECT_DOUBLE_EQ(c.species[1].diameter_m, 0.00368 / table[i].dr);
        EXPECT_EQ(c.contact.fines_hopper.rolling_friction, 0.9);   // Test 15
        EXPECT_EQ(c.run.max_discharge_time_s, 30.0);
    }
    // Digest: from about 120 thousand particles (A) to about 1.25 million (H).
    EXPECT_NEAR(estimated_particle_count(named(s, "A")), 1.23e5, 0.05e5);
    EXPECT_NEAR(estimated_particle_count(named(s, "H")), 1.25e6, 0.03e6);
}

TEST(StudyFiles, CalibrationHasTests1To18WithTheirCoefficients) {
    const Study s = study_file("calibration.json");
    ASSERT_EQ(s.cases.size(), 18u);
    for (int t = 1; t <= 18; ++t) EXPECT_EQ(s.cases[t - 1].name, "Test" + std::to_string(t));
    for (int t = 1; t <= 9; ++t) EXPECT_EQ(s.cases[t - 1].species.size(), 1u) << t;
    for (int t = 10; t <= 18; ++t) EXPECT_EQ(s.cases[t - 1].species.size(), 2u) << t;

    const SiloCase& t3 = named(s, "Test3");
    EXPECT_EQ(t3.contact.rolling_model, RollingModel::cdt);
    EXPECT_EQ(t3.contact.coarse_coarse.sliding_friction, 0.8);
    const SiloCase& t6 = named(s, "Test6");   // the one that jammed: wall sliding 0.2
    EXPECT_EQ(t6.contact.coarse_bin.sliding_friction, 0.2);
    EXPECT_EQ(t6.contact.coarse_hopper.sliding_friction, 0.2);
    const SiloCase& t8 = named(s, "Test8");
    EXPECT_EQ(t8.contact.coarse_coarse.sliding_friction, 0.4);
    EXPECT_EQ(t8.contact.coarse_coarse.rolling_friction, 0.3);
    EXPECT_EQ(t8.contact.coarse_hopper.rolling_friction, 0.6);
    const SiloCase& t14 = named(s, "Test14");
    EXPECT_EQ(t14.contact.coarse_fines.rolling_friction, 0.1);
    EXPECT_EQ(t14.contact.fines_bin.rolling_friction, 0.8);
    const SiloCase& t15 = named(s, "Test15");
    EXPECT_EQ(t15.fines_fraction, 0.3);
    EXPECT_EQ(t15.contact.fines_fines.rolling_friction, 0.7);
    EXPECT_EQ(t15.contact.fines_hopper.rolling_friction, 0.9);
    const SiloCase& t16 = named(s, "Test16");
    EXPECT_EQ(t16.contact.fines_hopper.sliding_friction, 0.6);
    EXPECT_EQ(named(s, "Test17").fines_fraction, 0.1);
    EXPECT_EQ(named(s, "Test18").fines_fraction, 0.5);
}

TEST(StudyFiles, QuickIsSmallEnoughForASmokeRun) {
    const Study s = study_file("quick.json");
    ASSERT_EQ(s.cases.size(), 4u);
    long long total = 0;
    for (const SiloCase& c : s.cases) {
        SCOPED_TRACE(c.name);
        const long long n = estimated_particle_count(c);
        EXPECT_GE(n, 1000);
        EXPECT_LE(n, 15000);
        total += n;
        EXPECT_LT(c.geometry.outlet_diameter_m, c.geometry.bin_diameter_m);
        EXPECT_EQ(c.scale, 0.02);
    }
    // Budget: ~1.5 s simulated per case at dt = 1e-5 s and >= 5e6 particle-steps/s on 2 cores,
    // within 15 minutes.
    const double seconds = total * (1.5 / 1e-5) / 5e6;
    EXPECT_LT(seconds, 15 * 60) << total << " particles";
}

// Every field the parser accepts is in study.schema.json and study-format.md, and nothing more.
TEST(StudyFiles, SchemaAndFormatDocumentEveryField) {
    const json schema = json::parse(read_text("schema/study.schema.json"));
    const std::string doc = read_text("schema/study-format.md");
    std::set<std::string> in_schema;
    auto walk = [&](auto&& self, const json& ref_or_node, const std::string& path) -> void {
        const json& node = ref_or_node.contains("$ref")   // local references only: "#/$defs/pair"
                               ? schema.at(json::json_pointer(ref_or_node["$ref"].get<std::string>().substr(1)))
                               : ref_or_node;
        if (!node.contains("properties")) {
            in_schema.insert(path);
            return;
        }
        for (const auto& [key, sub] : node["properties"].items()) self(self, sub, path + "/" + key);
    };
    walk(walk, schema, "");

    std::set<std::string> accepted{"/format_version", "/name", "/description", "/matrix", "/cases"};
    for (const std::string& p : granary::silo::study_field_paths()) accepted.insert(p);
    EXPECT_EQ(in_schema, accepted);
    for (const std::string& p : accepted) {
        const std::string key = p.substr(p.rfind('/') + 1);
        EXPECT_NE(doc.find("`" + key + "`"), std::string::npos) << key << " missing from study-format.md";
    }
}

TEST(StudyFiles, EveryShippedStudyPassesTheDefaultCostLimit) {
    for (const char* name : {"thesis.json", "calibration.json", "quick.json"}) {
        const Study s = parse_study_text(read_text(std::string("studies/") + name), {kDefaultMaxParticleSteps});
        double most = 0;
        for (const SiloCase& c : s.cases) most = std::max(most, estimated_cost(c).particle_steps);
        EXPECT_LT(most, kDefaultMaxParticleSteps) << name;
        std::printf("%s: the costliest case is estimated at %.3g particle-steps\n", name, most);
    }
}
