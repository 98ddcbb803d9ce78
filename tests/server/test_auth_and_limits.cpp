// Who may call the API (the authorization decision, and over real loopback HTTP), the limits a
// submission must pass (bounds and the cost estimate, refused by field and changing nothing),
// seeds kept exactly, and a jammed run shown without a flow rate.
#include <gtest/gtest.h>

#include "api/authorization.hpp"
#include "common/errors.hpp"
#include "store/queue.hpp"
#include "catalog/study_catalog.hpp"
#include "support/fake_runner.hpp"
#include "support/in_process_server.hpp"
#include "support/study_db.hpp"
#include "silo/case_json.hpp"

namespace granary::server {
namespace {

using testing::InProcessServer;
using testing::TempDir;
using testing::body_json;
using nlohmann::json;

const AuthPolicy kPolicy{"s3cret-token", false};

TEST(Authorization, TheBearerSchemeIsCaseInsensitive) {
    for (const char* header : {"Bearer s3cret-token", "bearer s3cret-token", "BEARER s3cret-token",
                               "bEaReR   s3cret-token "})
        EXPECT_TRUE(authorize(kPolicy, "POST", "/api/studies", "127.0.0.1", {header}).allowed) << header;
    for (const char* header : {"Bearers3cret-token", "Basic s3cret-token", "Bearer", "Bearer wrong", "s3cret-token"}) {
        AuthDecision d = authorize(kPolicy, "POST", "/api/studies", "127.0.0.1", {header});
        EXPECT_FALSE(d.allowed) << header;
        EXPECT_EQ(d.status, 401) << header;
        EXPECT_EQ(d.field, "Authorization");
    }
}

TEST(Authorization, TwoAuthorizationHeadersAreRefusedWhicheverComesFirst) {
    for (const std::vector<std::string>& headers :
         {std::vector<std::string>{"Bearer s3cret-token", "Bearer wrong"},
          std::vector<std::string>{"Bearer wrong", "Bearer s3cret-token"},
          std::vector<std::string>{"Bearer s3cret-token", "Bearer s3cret-token"}}) {
        AuthDecision d = authorize(kPolicy, "POST", "/api/studies", "127.0.0.1", headers);
        EXPECT_FALSE(d.allowed);
        EXPECT_EQ(d.status, 400);
        EXPECT_NE(d.reason.find("one Authorization header"), std::string::npos) << d.reason;
        // Ambiguous credentials are refused for an open read too.
        EXPECT_FALSE(authorize(kPolicy, "GET", "/api/studies", "127.0.0.1", headers).allowed);
    }
}

TEST(Authorization, ReadsAreOpenFromLoopbackUnlessProtected) {
    EXPECT_TRUE(authorize(kPolicy, "GET", "/api/studies", "127.0.0.1", {}).allowed);
    EXPECT_TRUE(authorize(kPolicy, "HEAD", "/api/studies", "::1", {}).allowed);
    EXPECT_FALSE(authorize(kPolicy, "GET", "/api/studies", "10.0.0.5", {}).allowed);
    EXPECT_FALSE(authorize(kPolicy, "POST", "/api/studies", "127.0.0.1", {}).allowed);
    const AuthPolicy protect{"s3cret-token", true};
    AuthDecision d = authorize(protect, "GET", "/api/studies", "127.0.0.1", {});
    EXPECT_FALSE(d.allowed);
    EXPECT_EQ(d.status, 401);
    EXPECT_TRUE(authorize(protect, "GET", "/api/studies", "127.0.0.1", {"Bearer s3cret-token"}).allowed);
    EXPECT_TRUE(authorize(protect, "GET", "/healthz", "10.0.0.5", {}).allowed);
    EXPECT_TRUE(is_loopback_address("127.0.0.1"));
    EXPECT_FALSE(is_loopback_address("1270.0.0.1"));
}

class LimitsOverHttp : public ::testing::Test {
protected:
    static ApiConfig protected_config() {
        ApiConfig c = InProcessServer::default_config();
        c.protect_reads = true;
        return c;
    }
    httplib::Result post(const std::string& body, httplib::Headers headers = {}) {
        return testing::loopback_client(server_.port()).Post("/api/studies", headers, body, "application/json");
    }
    httplib::Headers bearer(const std::string& scheme = "Bearer") {
        return {{"Authorization", scheme + " " + InProcessServer::kToken}};
    }
    long long studies() { return testing::db_count(dir_.file("api.db"), "SELECT COUNT(*) FROM studies"); }

    TempDir dir_;
    InProcessServer server_{dir_.file("api.db"), protected_config()};
};

TEST_F(LimitsOverHttp, LowerCaseBearerIsAcceptedAndTwoAuthorizationHeadersAreRefused) {
    auto lower = post(testing::small_study("lower", 1), bearer("bearer"));
    ASSERT_TRUE(lower);
    EXPECT_EQ(lower->status, 201) << lower->body;
    httplib::Headers two{{"Authorization", std::string("Bearer ") + InProcessServer::kToken},
                         {"Authorization", "Bearer not-the-token"}};
    auto twice = post(testing::small_study("twice", 1), two);
    ASSERT_TRUE(twice);
    EXPECT_EQ(twice->status, 400) << twice->body;
    EXPECT_EQ(body_json(twice)["error"]["field"], "Authorization");
    EXPECT_EQ(studies(), 1);
}

TEST_F(LimitsOverHttp, ProtectedReadsNeedTheTokenButHealthzStaysOpen) {
    auto anonymous = server_.reader().Get("/api/studies");
    ASSERT_TRUE(anonymous);
    EXPECT_EQ(anonymous->status, 401);
    EXPECT_EQ(anonymous->get_header_value("WWW-Authenticate"), "Bearer");
    for (const char* path : {"/api/jobs/1", "/metrics", "/api/studies/1/results"})
        EXPECT_EQ(server_.reader().Get(path)->status, 401) << path;
    EXPECT_EQ(server_.writer().Get("/api/studies")->status, 200);
    EXPECT_EQ(server_.reader().Get("/healthz")->status, 200);
}

json study_with(const std::string& pointer, json value) {
    json s = testing::small_study_json("limits", 1);
    s[json::json_pointer(pointer)] = std::move(value);
    return s;
}

TEST_F(LimitsOverHttp, InputsThatCouldNeverFinishAreRefusedByFieldAndStoreNothing) {
    struct Bad {
        json study;
        std::string field;
    };
    const std::vector<Bad> bad{
        {study_with("/run/threads", 100000), "/run/threads"},
        {study_with("/run/time_step_s", 4.9e-324), "/run/time_step_s"},
        {study_with("/run/max_discharge_time_s", 1.79e308), "/run/max_discharge_time_s"},
        {study_with("/run/max_fill_time_s", 1.79e308), "/run/max_fill_time_s"},
        {study_with("/run/max_settle_time_s", 1.79e308), "/run/max_settle_time_s"},
        {study_with("/particles/fill_mass_kg", 4.9e-324), "/particles/fill_mass_kg"},
        {study_with("/run/seed", 9223372036854775808ULL), "/run/seed"},   // 2^63
        // Within every bound, but 1000 s of fill, settle and discharge at 1e-6 s is over the default cost limit.
        {[] {
             json s = study_with("/run/time_step_s", 1e-6);
             s["run"]["max_fill_time_s"] = 1000;
             s["run"]["max_settle_time_s"] = 1000;
             s["run"]["max_discharge_time_s"] = 1000;
             s["run"]["sample_interval_s"] = 0.01;
             s["run"]["scale"] = 1;
             s["run"]["scale_geometry"] = false;
             return s;
         }(),
         "/run/max_discharge_time_s"},
    };
    for (const Bad& b : bad) {
        auto res = post(b.study.dump(), bearer());
        ASSERT_TRUE(res);
        EXPECT_EQ(res->status, 400) << b.field << ": " << res->body;
        EXPECT_EQ(body_json(res)["error"]["field"], b.field) << res->body;
    }
    EXPECT_EQ(studies(), 0);
}

TEST(Submission, TheCostLimitIsTheServersToChoose) {
    TempDir dir;
    Store store(dir.file("s.db"));
    json s = testing::small_study_json("cost", 1);
    SubmitPolicy tight;
    tight.max_particle_steps = 1e6;
    try {
        StudyCatalog(store).submit({s.dump(), "s.json", std::nullopt}, tight);
        FAIL() << "a study over the configured limit was accepted";
    } catch (const ServiceError& e) {
        EXPECT_EQ(e.kind, ErrorKind::bad_request);
        EXPECT_EQ(e.field, "/run/max_discharge_time_s");
        EXPECT_NE(e.reason.find("1e+06"), std::string::npos) << e.reason;
    }
    SubmitPolicy none;
    none.max_particle_steps = 0;
    EXPECT_EQ(StudyCatalog(store).submit({s.dump(), "s.json", std::nullopt}, none)["jobs_total"], 4);
}

TEST(Submission, ASeedNearTwoToTheSixtyThreeIsKeptExactly) {
    TempDir dir;
    Store store(dir.file("s.db"));
    const std::uint64_t seed = 9223372036854775806ULL;   // 2^63 - 2: replicates 0 and 1 fit
    json s = testing::small_study_json("seed", 2);
    s["run"]["seed"] = seed;
    StudyCatalog(store).submit({s.dump(), "s.json", std::nullopt}, SubmitPolicy{});
    Statement q = store.prepare("SELECT MIN(seed), MAX(seed), typeof(MAX(seed)) FROM jobs");
    q.step();
    EXPECT_EQ(static_cast<std::uint64_t>(q.integer(0)), seed);
    EXPECT_EQ(static_cast<std::uint64_t>(q.integer(1)), seed + 1);
    EXPECT_EQ(q.text(2), "integer");
    EXPECT_EQ(StudyCatalog(store).job(2)["provenance"]["seed"].get<std::uint64_t>(), seed + 1);
    EXPECT_EQ(StudyCatalog(store).job(2)["case_input"]["run"]["seed"].get<std::uint64_t>(), seed + 1);
}

TEST(JobView, AJammedRunHasNoFlowRate) {
    TempDir dir;
    Store store(dir.file("j.db"));
    json s = testing::small_study_json("jam", 1);
    s.erase("matrix");
    s["particles"]["diameter_ratio"] = 2.16;
    s["particles"]["fines_fraction"] = 0.1;
    s["cases"] = json::parse(R"([{"name": "jam"}, {"name": "flows"}])");
    StudyCatalog(store).submit({s.dump(), "s.json", std::nullopt}, SubmitPolicy{});
    JobQueue queue(store);
    while (auto claim = queue.claim({"w", "h", "v"})) {
        silo::SiloResult r = testing::FakeRunner::result_for(silo::case_from_json(claim->case_json), 7);
        if (r.jammed) r.flow.rate_kg_s = 0.0;   // what the engine leaves in a jammed run's unused fit
        ASSERT_TRUE(queue.complete(claim->lease_token, r).held);
    }
    json jammed = StudyCatalog(store).job(1)["result"];
    ASSERT_TRUE(jammed["jammed"].get<bool>());
    EXPECT_TRUE(jammed["flow_rate_kg_s"].is_null()) << jammed.dump();
    EXPECT_FALSE(jammed["flow_valid"].get<bool>());
    json flowing = StudyCatalog(store).job(2)["result"];
    EXPECT_FALSE(flowing["jammed"].get<bool>());
    EXPECT_TRUE(flowing["flow_rate_kg_s"].is_number()) << flowing.dump();
    EXPECT_EQ(testing::db_count(dir.file("j.db"), "SELECT COUNT(*) FROM results WHERE flow_rate_kg_s IS NULL"), 1);
}

}  // namespace
}  // namespace granary::server
