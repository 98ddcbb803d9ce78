// Malformed requests of every kind: each gets a 4xx whose body names the field and the
// reason, the server stays up, and the database is unchanged (compared as a full SQL dump).
#include <gtest/gtest.h>

#include "support/in_process_server.hpp"

namespace granary::server {
namespace {

using testing::InProcessServer;
using testing::TempDir;
using nlohmann::json;

struct BadRequest {
    std::string method, path, body;
    std::string expect_field;                 // substring the error's field must contain ("" = any)
    httplib::Headers headers{};
};

std::string dump(const std::string& db) {
    TempDir scratch;
    auto r = testing::run_command({"/usr/bin/sqlite3", db, ".dump"}, scratch.file("dump.log"), 30);
    EXPECT_EQ(r.code, 0) << r.output;
    return r.output;
}

json mutated(const std::function<void(json&)>& change) {
    json s = testing::small_study_json();
    change(s);
    return s;
}

std::vector<BadRequest> study_mutations() {
    std::vector<std::pair<std::function<void(json&)>, std::string>> changes{
        {[](json& s) { s["matrix"]["diameter_ratio"] = {1.0}; }, "diameter_ratio"},
        {[](json& s) { s["matrix"]["diameter_ratio"] = {0.5}; }, "diameter_ratio"},
        {[](json& s) { s["matrix"]["diameter_ratio"] = {-3}; }, "diameter_ratio"},
        {[](json& s) { s["matrix"]["diameter_ratio"] = {"two"}; }, "diameter_ratio"},
        {[](json& s) { s["matrix"]["diameter_ratio"] = 2.16; }, "diameter_ratio"},
        {[](json& s) { s["matrix"]["fines_fraction"] = {1.5}; }, "fines_fraction"},
        {[](json& s) { s["matrix"]["fines_fraction"] = {-0.1}; }, "fines_fraction"},
        {[](json& s) { s["matrix"]["fines_fraction"] = {true}; }, "fines_fraction"},
        {[](json& s) { s["particles"]["fill_mass_kg"] = 1e6; }, ""},   // millions of particles
        {[](json& s) { s["particles"]["fill_mass_kg"] = -1; }, "fill_mass_kg"},
        {[](json& s) { s["particles"]["fill_mass_kg"] = "heavy"; }, "fill_mass_kg"},
        {[](json& s) { s["run"]["scale"] = 1.0; s["particles"]["fill_mass_kg"] = 500; }, ""},
        {[](json& s) { s["run"]["max_fill_time_s"] = -1; }, "max_fill_time_s"},
        {[](json& s) { s["run"]["max_discharge_time_s"] = -5; }, "max_discharge_time_s"},
        {[](json& s) { s["run"]["max_settle_time_s"] = -0.1; }, "max_settle_time_s"},
        {[](json& s) { s["run"]["time_step_s"] = -1e-5; }, "time_step_s"},
        {[](json& s) { s["run"]["time_step_s"] = 0; }, "time_step_s"},
        {[](json& s) { s["run"]["replicates"] = 0; }, "replicates"},
        {[](json& s) { s["run"]["replicates"] = 2.5; }, "replicates"},
        {[](json& s) { s["run"]["replicates"] = 100000; }, ""},
        {[](json& s) { s["run"]["threads"] = 0; }, "threads"},
        {[](json& s) { s["run"]["threads"] = 100000; }, "threads"},
        {[](json& s) { s["run"]["time_step_s"] = 4.9e-324; }, "time_step_s"},
        {[](json& s) { s["run"]["max_discharge_time_s"] = 1.79e308; }, "max_discharge_time_s"},
        {[](json& s) { s["particles"]["fill_mass_kg"] = 4.9e-324; }, "fill_mass_kg"},
        {[](json& s) { s["run"]["seed"] = 18446744073709551615ULL; }, "seed"},
        {[](json& s) { s["run"]["speed_skin_cap"] = 0.5; }, "speed_skin_cap"},
        {[](json& s) { s["run"]["speed_skin_cap"] = 100; }, "speed_skin_cap"},
        {[](json& s) { s["run"]["scale"] = 0; }, "scale"},
        {[](json& s) { s["run"]["scale"] = 3; }, "scale"},
        {[](json& s) { s["run"]["seed"] = -1; }, "seed"},
        {[](json& s) { s["colour"] = "blue"; }, "colour"},
        {[](json& s) { s["run"]["speed"] = 11; }, "speed"},
        {[](json& s) { s["name"] = ""; }, "name"},
        {[](json& s) { s["name"] = "../../etc/passwd"; }, "name"},
        {[](json& s) { s["name"] = std::string(5000, 'n'); }, "name"},
        {[](json& s) { s["name"] = 7; }, "name"},
        {[](json& s) { s["format_version"] = 99; }, "format_version"},
        {[](json& s) { s["format_version"] = "1"; }, "format_version"},
        {[](json& s) { s["matrix"] = "all"; }, "matrix"},
        {[](json& s) { s["geometry"] = {{"outlet_diameter_m", -0.029}}; }, "outlet_diameter_m"},
        {[](json& s) { s["geometry"] = {{"hopper_angle_deg", 120}}; }, "hopper_angle_deg"},
        {[](json& s) { s["cases"] = {{{"name", "x"}, {"particles", {{"fines_fraction", 2}}}}}; }, "fines_fraction"},
        {[](json& s) { s["cases"] = "A"; }, "cases"},
    };
    std::vector<BadRequest> out;
    for (auto& [change, field] : changes) out.push_back({"POST", "/api/studies", mutated(change).dump(), field});
    return out;
}

std::vector<BadRequest> malformed_requests() {
    const std::string study = testing::small_study();
    std::vector<BadRequest> out{
        // Not JSON, or not a study at all.
        {"POST", "/api/studies", "", ""},
        {"POST", "/api/studies", "{", ""},
        {"POST", "/api/studies", "{\"name\":", ""},
        {"POST", "/api/studies", "nul", ""},
        {"POST", "/api/studies", "{'name': 'x'}", ""},
        {"POST", "/api/studies", "\xff\xfe\x00\x01", ""},
        {"POST", "/api/studies", "[]", ""},
        {"POST", "/api/studies", "42", ""},
        {"POST", "/api/studies", "\"study\"", ""},
        {"POST", "/api/studies", "null", ""},
        {"POST", "/api/studies", std::string(10000, '[') + std::string(10000, ']'), ""},
        {"POST", "/api/studies", std::string(2 << 20, ' ') + study, "body"},   // over the study size limit
        // Parameters and headers.
        {"POST", "/api/studies?colour=red", study, "colour"},
        {"POST", "/api/studies?file=a%20b", study, "file"},
        {"POST", "/api/studies?file=x&file=y", study, "file"},
        {"POST", "/api/studies?%zz=1", study, "query"},
        {"POST", "/api/studies", study, "Idempotency-Key", {{"Idempotency-Key", "has spaces"}}},
        {"POST", "/api/studies", study, "Authorization", {{"Authorization", "Bearer another-token"}}},   // a second one
        {"POST", "/api/studies", study, "Idempotency-Key", {{"Idempotency-Key", std::string(300, 'k')}}},
        {"GET", "/api/studies/abc", "", "study_id"},
        {"GET", "/api/studies/0", "", "study_id"},
        {"GET", "/api/studies/-1", "", "study_id"},
        {"GET", "/api/studies/1.5", "", "study_id"},
        {"GET", "/api/studies/99999999999999999999999", "", "study_id"},
        {"GET", "/api/studies/999", "", "study_id"},
        {"GET", "/api/studies?page=2", "", "page"},
        {"GET", "/api/studies/1/results?format=xml", "", "format"},
        {"GET", "/api/studies/1/results?format=csv&table=everything", "", "table"},
        {"GET", "/api/studies/1/results?table=segregation", "", "table"},
        {"GET", "/api/studies/1/results?format=csv&format=json", "", "format"},
        {"GET", "/api/studies/1/plots/pie.svg", "", "name"},
        {"GET", "/api/studies/1/plots/flowrate.gif", "", "path"},
        {"GET", "/api/studies/1/plots/flowrate.svg?format=png", "", "format"},
        {"GET", "/api/jobs/x", "", "job_id"},
        {"GET", "/api/jobs/424242", "", "job_id"},
        {"GET", "/api/jobs/1/timeseries.csv", "", "state"},
        {"GET", "/api/nothing/here", "", "path"},
        {"DELETE", "/api/studies/1", "", ""},
        // Cancel and retry take no body.
        {"POST", "/api/jobs/1/cancel", "{\"force\": true}", "force"},
        {"POST", "/api/jobs/1/cancel", "[1]", ""},
        {"POST", "/api/jobs/1/cancel", "{", "body"},
        {"POST", "/api/jobs/abc/retry", "", "job_id"},
        {"POST", "/api/jobs/1/retry", "", "state"},     // queued: nothing to retry
        {"POST", "/api/jobs/77/cancel", "", "job_id"},
        {"POST", "/api/studies/77/cancel", "", "study_id"},
        {"POST", "/api/studies/1/retry", "{\"all\": 1}", "all"},
        // Worker endpoints.
        {"POST", "/api/worker/claim", "", "body"},
        {"POST", "/api/worker/claim", "{}", "worker_id"},
        {"POST", "/api/worker/claim", R"({"worker_id": 5, "host": "h", "engine_version": "v"})", "worker_id"},
        {"POST", "/api/worker/claim", R"({"worker_id": "w", "host": "h", "engine_version": "v", "gpu": true})", "gpu"},
        {"POST", "/api/worker/claim", R"({"worker_id": "w", "host": "h", "engine_version": "v", "study_id": "one"})",
         "study_id"},
        {"POST", "/api/worker/heartbeat", R"({"lease_token": "nope"})", "lease_token"},
        {"POST", "/api/worker/heartbeat", R"({"lease_token": 12})", "lease_token"},
        {"POST", "/api/worker/heartbeat",
         R"({"lease_token": "nope", "progress": {"phase": "fill", "fraction_done": 2, "simulated_time_s": 0, "particles_inside": 1}})",
         "fraction_done"},
        {"POST", "/api/worker/heartbeat",
         R"({"lease_token": "nope", "progress": {"phase": "fill", "fraction_done": 0.5, "simulated_time_s": "soon", "particles_inside": 1}})",
         "simulated_time_s"},
        {"POST", "/api/worker/heartbeat", R"({"lease_token": "nope", "progress": [1, 2]})", "progress"},
        {"POST", "/api/worker/complete", R"({"lease_token": "nope"})", "result"},
        {"POST", "/api/worker/complete", R"({"lease_token": "nope", "result": 3})", "result"},
        {"POST", "/api/worker/complete", R"({"lease_token": "nope", "result": {}})", ""},
        {"POST", "/api/worker/complete", R"({"lease_token": "nope", "result": {"case_name": []}})", "result"},
        {"POST", "/api/worker/fail", R"({"lease_token": "nope", "error": "x", "deterministic": "yes"})", "deterministic"},
        {"POST", "/api/worker/fail", R"({"lease_token": "nope", "error": "x", "deterministic": false})", "lease_token"},
        {"POST", "/api/worker/release", R"({"lease_token": "nope"})", "lease_token"},
        {"POST", "/api/worker/release", R"({"lease_token": "nope", "why": "bored"})", "why"},
        // Measured data and diagnoses (study 1 has no measured data, so no diagnosis can start).
        {"POST", "/api/studies/1/measured", "{}", "/rows"},
        {"POST", "/api/studies/1/measured", R"({"rows": [{"mixture": "A"}]})", "/rows/0/dr"},
        {"POST", "/api/studies/1/measured?sheet=2", "{}", "sheet"},
        {"POST", "/api/studies/9/measured", "{}", "study_id"},
        {"GET", "/api/studies/1/measured", "", "measured"},
        {"GET", "/api/studies/1/measured?version=0", "", "version"},
        {"POST", "/api/studies/1/diagnose", "{}", "measured"},
        {"POST", "/api/studies/1/diagnose", R"({"colour": "red"})", "/colour"},
        {"POST", "/api/studies/1/diagnose", "[]", "/"},
        {"POST", "/api/studies/x/diagnose", "{}", "study_id"},
        {"GET", "/api/studies/9/diagnoses", "", "study_id"},
        {"GET", "/api/diagnoses/1", "", "diagnosis_id"},
        {"GET", "/api/diagnoses/one", "", "diagnosis_id"},
        {"GET", "/api/diagnoses/1/report.txt", "", "diagnosis_id"},
        {"POST", "/api/diagnoses/1/cancel", "", "diagnosis_id"},
    };
    auto studies = study_mutations();
    out.insert(out.end(), studies.begin(), studies.end());
    return out;
}

TEST(Fuzz, EveryMalformedRequestGetsANamedFourHundredAndChangesNothing) {
    TempDir dir;
    const std::string db = dir.file("fuzz.db");
    server::ApiConfig config = InProcessServer::default_config();
    config.max_body_bytes = 4 << 20;
    InProcessServer server(db, config);
    auto writer = server.writer();
    auto first = writer.Post("/api/studies", testing::small_study(), "application/json");
    ASSERT_TRUE(first);
    ASSERT_EQ(first->status, 201) << first->body;
    const std::string before = dump(db);

    for (const auto& bad : malformed_requests()) {
        SCOPED_TRACE(bad.method + " " + bad.path + " " + bad.body.substr(0, 120));
        httplib::Result res = bad.method == "GET"    ? writer.Get(bad.path.c_str(), bad.headers)
                              : bad.method == "POST" ? writer.Post(bad.path.c_str(), bad.headers, bad.body, "application/json")
                                                     : writer.Delete(bad.path.c_str(), bad.headers);
        ASSERT_TRUE(res) << httplib::to_string(res.error());
        EXPECT_GE(res->status, 400);
        EXPECT_LT(res->status, 500) << res->body;
        json body = json::parse(res->body, nullptr, false);
        ASSERT_TRUE(body.is_object()) << res->body;
        ASSERT_TRUE(body["error"].is_object()) << res->body;
        ASSERT_TRUE(body["error"]["field"].is_string()) << res->body;
        EXPECT_FALSE(body["error"]["field"].get<std::string>().empty()) << res->body;
        EXPECT_FALSE(body["error"]["reason"].get<std::string>().empty()) << res->body;
        EXPECT_NE(body["error"]["field"].get<std::string>().find(bad.expect_field), std::string::npos) << res->body;
        EXPECT_EQ(server.reader().Get("/healthz")->status, 200);
    }
    EXPECT_EQ(dump(db), before);
}

TEST(Fuzz, OversizedBodiesAreRefusedBeforeTheyAreRead) {
    TempDir dir;
    server::ApiConfig config = InProcessServer::default_config();
    config.max_body_bytes = 1 << 20;
    InProcessServer server(dir.file("big.db"), config);
    auto res = server.writer().Post("/api/worker/claim", std::string(3 << 20, 'x'), "application/json");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 413);
    EXPECT_EQ(json::parse(res->body)["error"]["field"], "body");
    EXPECT_EQ(server.reader().Get("/healthz")->status, 200);
}

}  // namespace
}  // namespace granary::server
