// The HTTP API over real loopback HTTP (server in a thread of this process).
#include <gtest/gtest.h>

#include <algorithm>
#include <thread>

#include "support/fake_runner.hpp"
#include "support/http_worker.hpp"
#include "support/in_process_server.hpp"
#include "store/queue.hpp"
#include "store/store.hpp"

namespace granary::server {
namespace {

using testing::InProcessServer;
using testing::TempDir;
using testing::body_json;
using nlohmann::json;

class HttpApiTest : public ::testing::Test {
protected:
    HttpApiTest() : server_(dir_.file("api.db")) {}

    json post_study(const std::string& text, const std::string& key = "") {
        httplib::Headers headers;
        if (!key.empty()) headers.emplace("Idempotency-Key", key);
        auto res = server_.writer().Post("/api/studies?file=small.json", headers, text, "application/json");
        EXPECT_TRUE(res);
        last_status_ = res ? res->status : 0;
        return body_json(res);
    }
    void run_all_jobs() { testing::run_all_jobs_over_http(server_, dir_.file("ckpt")); }

    TempDir dir_;
    InProcessServer server_;
    int last_status_ = 0;
};

TEST_F(HttpApiTest, HealthAndMetricsAreServed) {
    auto health = server_.reader().Get("/healthz");
    ASSERT_TRUE(health);
    EXPECT_EQ(health->status, 200);
    EXPECT_EQ(body_json(health)["status"], "ok");
    post_study(testing::small_study());
    auto metrics = server_.reader().Get("/metrics");
    ASSERT_TRUE(metrics);
    EXPECT_EQ(metrics->status, 200);
    EXPECT_NE(metrics->body.find("granary_jobs{state=\"queued\"} 8"), std::string::npos) << metrics->body;
    EXPECT_NE(metrics->body.find("granary_jobs_done_total 0"), std::string::npos);
    EXPECT_NE(metrics->body.find("granary_job_failures_total 0"), std::string::npos);
}

TEST_F(HttpApiTest, MetricsCountFailedAttemptsApartFromLostLeases) {
    post_study(testing::small_study());
    Store store(dir_.file("api.db"));
    QueueConfig quick;
    quick.lease_s = 0.05;
    JobQueue queue(store, quick);
    auto failing = queue.claim({"w", "h", "v"});
    ASSERT_TRUE(failing);
    queue.fail(failing->lease_token, "disk full", false);
    ASSERT_TRUE(queue.claim({"w", "h", "v"}));
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    ASSERT_EQ(queue.requeue_expired(), 1);
    auto metrics = server_.reader().Get("/metrics");
    ASSERT_TRUE(metrics);
    EXPECT_NE(metrics->body.find("granary_job_failures_total 1\n"), std::string::npos) << metrics->body;
    EXPECT_NE(metrics->body.find("granary_job_lost_attempts_total 1\n"), std::string::npos) << metrics->body;
    EXPECT_NE(metrics->body.find("# TYPE granary_job_lost_attempts_total counter"), std::string::npos);
    EXPECT_EQ(metrics->body.find("failed or lost"), std::string::npos) << "failures no longer count lost leases";
}

TEST_F(HttpApiTest, SubmittingReturnsTheStudyAndItsJobs) {
    json out = post_study(testing::small_study());
    EXPECT_EQ(last_status_, 201);
    EXPECT_EQ(out["id"], 1);
    EXPECT_EQ(out["jobs"].size(), 8u);
    EXPECT_EQ(out["counts"]["queued"], 8);
    EXPECT_EQ(out["source_name"], "small.json");
    json again = post_study(testing::small_study(), "k1");
    EXPECT_EQ(last_status_, 201);
    json twice = post_study(testing::small_study(), "k1");
    EXPECT_EQ(last_status_, 200);
    EXPECT_EQ(twice["id"], again["id"]);
    EXPECT_FALSE(twice["created"].get<bool>());
    json list = body_json(server_.reader().Get("/api/studies"));
    EXPECT_EQ(list["studies"].size(), 2u);
    json one = body_json(server_.reader().Get("/api/studies/2"));
    EXPECT_EQ(one["state"], "queued");
    EXPECT_EQ(one["progress"], 0.0);
}

TEST_F(HttpApiTest, ConcurrentSubmissionsWithOneKeyCreateOneStudy) {
    std::vector<std::thread> clients;
    std::vector<int> statuses(4, 0);
    for (int i = 0; i < 4; ++i)
        clients.emplace_back([&, i] {
            auto res = server_.writer().Post("/api/studies", {{"Idempotency-Key", "race-key"}}, testing::small_study(),
                                             "application/json");
            statuses[i] = res ? res->status : -1;
        });
    for (auto& c : clients) c.join();
    EXPECT_EQ(std::count(statuses.begin(), statuses.end(), 201), 1);
    EXPECT_EQ(std::count(statuses.begin(), statuses.end(), 200), 3);
    EXPECT_EQ(body_json(server_.reader().Get("/api/studies"))["studies"].size(), 1u);
}

TEST_F(HttpApiTest, ResultsPlotsAndJobDetailsAfterTheWorkIsDone) {
    post_study(testing::small_study());
    run_all_jobs();
    json study = body_json(server_.reader().Get("/api/studies/1"));
    EXPECT_EQ(study["state"], "done");
    EXPECT_EQ(study["progress"], 1.0);
    EXPECT_EQ(study["eta_s"], 0.0);

    json results = body_json(server_.reader().Get("/api/studies/1/results"));
    ASSERT_EQ(results["cases"].size(), 4u);
    const json& c = results["cases"][0];
    EXPECT_EQ(c["replicates_done"], 2);
    EXPECT_EQ(c["flow_rate_kg_s"]["n"], 2);
    EXPECT_TRUE(c["flow_rate_kg_s"]["spread"].is_number());
    EXPECT_TRUE(c["beverloo_kg_s"]["mean"].is_number());
    EXPECT_FALSE(c["jammed"].get<bool>());
    EXPECT_TRUE(c["porosity"]["mean"].is_number());
    EXPECT_EQ(c["segregation"].size(), 5u);

    auto csv = server_.reader().Get("/api/studies/1/results?format=csv");
    ASSERT_TRUE(csv);
    EXPECT_EQ(csv->status, 200);
    EXPECT_EQ(csv->get_header_value("Content-Type"), "text/csv");
    EXPECT_EQ(std::count(csv->body.begin(), csv->body.end(), '\n'), 1 + 4 * 3);   // 2 replicates and a mean per case
    auto seg = server_.reader().Get("/api/studies/1/results?format=csv&table=segregation");
    EXPECT_EQ(std::count(seg->body.begin(), seg->body.end(), '\n'), 1 + 4 * 3 * 5);

    for (const char* name : {"discharge", "segregation", "flowrate"}) {
        auto svg = server_.reader().Get((std::string("/api/studies/1/plots/") + name + ".svg").c_str());
        ASSERT_TRUE(svg);
        EXPECT_EQ(svg->status, 200) << name;
        EXPECT_EQ(svg->get_header_value("Content-Type"), "image/svg+xml");
        EXPECT_EQ(svg->body.rfind("<svg", 0), 0u) << name;
        EXPECT_NE(svg->body.find("</svg>"), std::string::npos);
    }
    auto missing = server_.reader().Get("/api/studies/1/plots/pie.svg");
    EXPECT_EQ(missing->status, 404);
    EXPECT_EQ(body_json(missing)["error"]["field"], "name");
    for (const char* path : {"/api/studies/1/plots/flowrate.png", "/api/studies/1/plots/flowrate?format=png"}) {
        auto png = server_.reader().Get(path);
        ASSERT_TRUE(png);
        EXPECT_EQ(png->status, 200) << path;
        EXPECT_EQ(png->get_header_value("Content-Type"), "image/png");
        EXPECT_EQ(png->body.substr(0, 4), "\x89PNG");
    }
    auto data = server_.reader().Get("/api/studies/1/plots/flowrate.csv");
    EXPECT_EQ(data->status, 200);
    EXPECT_EQ(data->get_header_value("Content-Type"), "text/csv");
    EXPECT_EQ(data->body.rfind("series,fines_fraction,flow_rate_kg_s,flow_rate_sample_sd_kg_s\n", 0), 0u) << data->body;
    auto contradicts = server_.reader().Get("/api/studies/1/plots/flowrate.svg?format=png");
    EXPECT_EQ(contradicts->status, 400);
    EXPECT_EQ(body_json(contradicts)["error"]["field"], "format");
    auto unknown = server_.reader().Get("/api/studies/1/plots/flowrate.gif");
    EXPECT_EQ(unknown->status, 400);
    EXPECT_EQ(body_json(unknown)["error"]["field"], "path");
    EXPECT_EQ(server_.reader().Get("/api/studies/1/plots/flowrate?format=jpeg")->status, 400);

    json job = body_json(server_.reader().Get("/api/jobs/1"));
    EXPECT_EQ(job["state"], "done");
    EXPECT_EQ(job["attempts"].size(), 1u);
    EXPECT_EQ(job["provenance"]["study_file"], "small.json");
    EXPECT_EQ(job["provenance"]["engine_version"], "v");
    EXPECT_EQ(job["provenance"]["host"], "h");
    EXPECT_EQ(job["provenance"]["seed"], 1);
    EXPECT_EQ(job["provenance"]["threads"], 2);
    EXPECT_TRUE(job["provenance"]["started_at"].is_string());
    EXPECT_TRUE(job["provenance"]["ended_at"].is_string());
    EXPECT_EQ(job["provenance"]["study_sha256"].get<std::string>().size(), 64u);
    EXPECT_TRUE(job["result"]["flow_rate_kg_s"].is_number());
    auto series = server_.reader().Get("/api/jobs/1/timeseries.csv");
    EXPECT_EQ(series->status, 200);
    EXPECT_EQ(series->body.rfind("case,replicate,diameter_ratio,fines_fraction,time_s,discharged_kg,inside_kg,"
                                 "particles_inside,discharged_kg_coarse", 0), 0u) << series->body;
    EXPECT_EQ(std::count(series->body.begin(), series->body.end(), '\n'), 12);
}

TEST_F(HttpApiTest, CancelAndRetryThroughTheApi) {
    post_study(testing::small_study());
    auto cancel = server_.writer().Post("/api/jobs/3/cancel", "", "application/json");
    ASSERT_TRUE(cancel);
    EXPECT_EQ(cancel->status, 200);
    EXPECT_EQ(body_json(cancel)["state"], "cancelled");
    auto retry = server_.writer().Post("/api/jobs/3/retry", "{}", "application/json");
    EXPECT_EQ(body_json(retry)["state"], "queued");
    auto conflict = server_.writer().Post("/api/jobs/3/retry", "{}", "application/json");
    EXPECT_EQ(conflict->status, 409);
    EXPECT_EQ(body_json(conflict)["error"]["field"], "state");
    auto all = server_.writer().Post("/api/studies/1/cancel", "", "application/json");
    EXPECT_EQ(body_json(all)["changed"], 8);
    EXPECT_EQ(body_json(server_.writer().Post("/api/studies/1/retry", "", "application/json"))["changed"], 8);
    auto timeseries = server_.reader().Get("/api/jobs/3/timeseries.csv");
    EXPECT_EQ(timeseries->status, 409);
}

TEST_F(HttpApiTest, WritesNeedTheTokenAndReadsFromLoopbackDoNot) {
    auto anonymous = server_.reader().Post("/api/studies", testing::small_study(), "application/json");
    ASSERT_TRUE(anonymous);
    EXPECT_EQ(anonymous->status, 401);
    EXPECT_EQ(body_json(anonymous)["error"]["field"], "Authorization");
    auto wrong = testing::loopback_client(server_.port(), "not-the-token")
                     .Post("/api/studies", testing::small_study(), "application/json");
    EXPECT_EQ(wrong->status, 401);
    for (const char* path : {"/api/jobs/1/cancel", "/api/worker/claim", "/api/studies/1/retry"}) {
        auto res = server_.reader().Post(path, "{}", "application/json");
        EXPECT_EQ(res->status, 401) << path;
    }
    EXPECT_EQ(server_.reader().Get("/api/studies")->status, 200);
    EXPECT_TRUE(is_loopback_address("127.0.0.1"));
    EXPECT_TRUE(is_loopback_address("::1"));
    EXPECT_FALSE(is_loopback_address("10.0.0.5"));
    EXPECT_FALSE(is_loopback_address("1270.0.0.1"));
}

TEST_F(HttpApiTest, WorkerEndpointsRejectAStaleLease) {
    post_study(testing::small_study("s", 1));
    auto writer = server_.writer();
    auto claim = writer.Post("/api/worker/claim", R"({"worker_id":"a","host":"h","engine_version":"v"})",
                             "application/json");
    ASSERT_EQ(claim->status, 200);
    json c = body_json(claim)["claim"];
    writer.Post("/api/jobs/1/cancel", "", "application/json");
    json beat{{"lease_token", c["lease_token"]}};
    auto res = writer.Post("/api/worker/heartbeat", beat.dump(), "application/json");
    EXPECT_EQ(res->status, 409);
    EXPECT_NE(body_json(res)["error"]["reason"].get<std::string>().find("cancelled"), std::string::npos);
    // Take the rest; then a claim finds nothing, and says three jobs are still running.
    for (int i = 0; i < 3; ++i)
        writer.Post("/api/worker/claim", R"({"worker_id":"a","host":"h","engine_version":"v"})", "application/json");
    auto empty = writer.Post("/api/worker/claim", R"({"worker_id":"a","host":"h","engine_version":"v"})",
                             "application/json");
    EXPECT_EQ(empty->status, 200);
    EXPECT_TRUE(body_json(empty)["claim"].is_null());
    EXPECT_EQ(body_json(empty)["unfinished"], 3);
}

}  // namespace
}  // namespace granary::server
