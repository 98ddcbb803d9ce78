// Requests to /api/worker/* without the right token never take a place in the worker pool:
// a flood of them, over loopback, neither delays a real worker's heartbeats nor costs it a
// lease. The pool is made small (1 thread, 4 queued) so that a flood of a few connections
// would fill it if it reached it, as a few hundred would fill the default one.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "jobs/http_job_source.hpp"
#include "support/fake_runner.hpp"
#include "support/in_process_server.hpp"
#include "jobs/worker.hpp"

namespace granary::server {
namespace {

using testing::InProcessServer;
using testing::TempDir;

using Clock = std::chrono::steady_clock;

constexpr int kFloodClients = 8;
constexpr double kLease_s = 2.0;
constexpr int kJobs = 2;
constexpr double kFloodCap_s = 30.0;            // the flood ends with the worker, or at this at the latest
constexpr long kMaxRequestsPerClient = 200000;  // and each client sends at most this many

ApiConfig short_lease_config() {
    ApiConfig c = InProcessServer::default_config();
    c.queue.lease_s = kLease_s;
    return c;
}

http::Limits small_worker_pool() {
    http::Limits l;
    l.worker_threads = 1;
    l.max_queued_requests = 4;
    return l;
}

TEST(WorkerPoolAdmission, AFloodWithoutTheTokenNeverReachesTheWorkerPoolNorCostsARealWorkerItsLease) {
    TempDir dir;
    InProcessServer server(dir.file("flood.db"), short_lease_config(), small_worker_pool());
    {
        auto res = server.writer().Post("/api/studies?file=small.json", testing::small_study("small", 1),
                                        "application/json");
        ASSERT_TRUE(res);
        ASSERT_EQ(res->status, 201) << res->body;
    }

    std::atomic<bool> flood_stop{false};
    std::mutex figures_mutex;
    std::map<int, long> flood_statuses;   // HTTP status -> responses; 0: no response
    std::vector<std::thread> flood;
    const auto flood_start = Clock::now();
    for (int i = 0; i < kFloodClients; ++i) {
        flood.emplace_back([&, i] {
            // Half send no token, half a wrong one; both as fast as one keep-alive connection allows.
            httplib::Client client = testing::loopback_client(server.port(), i % 2 ? "not-the-token" : "");
            client.set_keep_alive(true);
            client.set_tcp_nodelay(true);   // no Nagle wait between the headers and the body
            client.set_read_timeout(5, 0);
            std::map<int, long> mine;
            const auto until = Clock::now() + std::chrono::duration<double>(kFloodCap_s);
            for (long n = 0; n < kMaxRequestsPerClient && !flood_stop.load() && Clock::now() < until; ++n) {
                auto res = client.Post("/api/worker/heartbeat", R"({"lease_token": "0123456789abcdef"})",
                                       "application/json");
                ++mine[res ? res->status : 0];
            }
            std::lock_guard lock(figures_mutex);
            for (auto [status, count] : mine) flood_statuses[status] += count;
        });
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));   // the flood is at full speed first

    std::mutex log_mutex;
    std::vector<std::string> worker_log;
    WorkerOptions o;
    o.exit_when_drained = true;
    o.checkpoint_dir = dir.file("ckpt");
    o.heartbeat_every_s = kLease_s / 8;
    o.idle_poll_s = 0.1;
    o.report_retry_s = 10;
    o.max_jobs = kJobs;
    o.log = [&](const std::string& line) {
        std::lock_guard lock(log_mutex);
        worker_log.push_back(line);
    };
    std::atomic<bool> worker_stop{false};
    // Each job outlives its lease (25 steps x 0.1 s = 2.5 s > 2 s): it holds only by heartbeats.
    HttpJobSource source(server.url(), InProcessServer::kToken, 10);
    const auto worker_start = Clock::now();
    WorkerStats stats;
    try {
        stats = Worker(source, testing::FakeRunner({25, 0.1, ""}), {"real", "host", "v"}, o, worker_stop).run();
    } catch (...) {
        flood_stop = true;
        for (auto& t : flood) t.join();
        throw;
    }
    const double worker_s = std::chrono::duration<double>(Clock::now() - worker_start).count();
    flood_stop = true;
    for (auto& t : flood) t.join();
    const double flood_s = std::chrono::duration<double>(Clock::now() - flood_start).count();

    long flood_total = 0;
    for (auto [status, count] : flood_statuses) flood_total += count;
    std::printf("flood: %d clients, %ld requests in %.1f s (%.0f/s):", kFloodClients, flood_total, flood_s,
                flood_total / flood_s);
    for (auto [status, count] : flood_statuses) std::printf(" HTTP %d x %ld", status, count);
    std::printf("\nworker: %d jobs completed, %d leases lost, %d failed in %.1f s (lease %.1f s)\n", stats.completed,
                stats.lost, stats.failed, worker_s, kLease_s);

    std::vector<std::string> troubled;   // the worker's lines about requests that did not get through
    for (const auto& line : worker_log)
        for (const char* word : {"503", "will keep trying", "failed", "giving up", "refused", "discarded", "rejected", "lost"})
            if (line.find(word) != std::string::npos) {
                troubled.push_back(line);
                break;
            }
    for (const auto& line : troubled) std::printf("worker: %s\n", line.c_str());

    EXPECT_EQ(stats.completed, kJobs);
    EXPECT_EQ(stats.lost, 0);
    EXPECT_EQ(stats.failed, 0);
    EXPECT_TRUE(troubled.empty()) << troubled.size() << " worker log lines about refused requests";
    EXPECT_GT(flood_total, 1000) << "the flood must be a flood";
    EXPECT_EQ(flood_statuses[401], flood_total) << "every flood request is answered 401";
    EXPECT_EQ(flood_statuses.count(503) ? flood_statuses[503] : 0, 0);

    auto attempts = server.writer().Get("/metrics");
    ASSERT_TRUE(attempts);
    EXPECT_NE(attempts->body.find("granary_attempts_total{state=\"lease_expired\"} 0"), std::string::npos)
        << attempts->body;
}

}  // namespace
}  // namespace granary::server
