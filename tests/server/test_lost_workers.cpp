// Lost workers are not the job's fault, a transient failure backs off with jitter, and a step
// of the wall clock expires no lease: the queue on a real database file, with a clock the
// tests move by hand.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <set>

#include "api/diagnosis_service.hpp"
#include "catalog/measured_catalog.hpp"
#include "store/queue.hpp"
#include "silo/study.hpp"
#include "catalog/study_catalog.hpp"
#include "support/diagnosis_support.hpp"
#include "support/fake_runner.hpp"
#include "support/study_db.hpp"
#include "support/test_env.hpp"

namespace granary::server {
namespace {

using testing::TempDir;
using nlohmann::json;

using testing::kAlice;
using testing::kBob;

// Wall and monotonic clocks that move only when told; uniform() cycles through given values.
class ManualClock final : public Clock {
public:
    double wall = 1.7e9, monotonic = 5000.0;
    std::vector<double> uniforms{0.5};
    double wall_s() const override { return wall; }
    double monotonic_s() const override { return monotonic; }
    std::string boot_id() const override { return "boot-1"; }
    double uniform() const override { return uniforms[next_++ % uniforms.size()]; }
    void advance(double s) {
        wall += s;
        monotonic += s;
    }

private:
    mutable std::size_t next_ = 0;
};

class LostWorkers : public ::testing::Test {
protected:
    LostWorkers() : store_(dir_.file("q.db")) {
        config_.lease_s = 30;
        config_.max_failures = 3;
        config_.max_lost_attempts = 5;
        config_.retry_backoff_s = 10;
        config_.clock = &clock_;
        StudyCatalog(store_).submit({testing::small_study("s", 1), "study.json", std::nullopt}, SubmitPolicy{});
    }
    long long count(const std::string& sql) { return testing::store_integer(store_, sql); }
    double real(const std::string& sql) { return testing::store_real(store_, sql); }

    TempDir dir_;
    Store store_;
    ManualClock clock_;
    QueueConfig config_;
};

TEST_F(LostWorkers, ExpiredLeasesCountApartFromFailuresUpToTheirOwnLimit) {
    JobQueue queue(store_, config_);
    // More lost attempts than max_failures: the job stays queued, none counts as a failure.
    for (int lost = 1; lost <= 4; ++lost) {
        auto claim = queue.claim(kAlice, std::nullopt);
        ASSERT_TRUE(claim);
        ASSERT_EQ(claim->job_id, 1) << "lost " << lost;   // back at once: no back-off for a lost worker
        clock_.advance(31);
        EXPECT_EQ(queue.requeue_expired(), 1);
        EXPECT_EQ(count("SELECT failures FROM jobs WHERE id = 1"), 0);
        EXPECT_EQ(count("SELECT lost_attempts FROM jobs WHERE id = 1"), lost);
        Statement s = store_.prepare("SELECT state FROM jobs WHERE id = 1");
        s.step();
        EXPECT_EQ(s.text(0), "queued");
    }
    // A transient failure still counts, on its own.
    auto fifth = queue.claim(kAlice);
    ASSERT_EQ(fifth->job_id, 1);
    EXPECT_EQ(queue.fail(fifth->lease_token, "disk full", false).job_state, "queued");
    EXPECT_EQ(count("SELECT failures FROM jobs WHERE id = 1"), 1);
    clock_.advance(20);   // past its back-off

    // The limit of lost attempts stops a job that takes down every worker.
    auto sixth = queue.claim(kAlice);
    ASSERT_EQ(sixth->job_id, 1);
    clock_.advance(31);
    queue.requeue_expired();
    Statement s = store_.prepare("SELECT state, error_kind, last_error, lost_attempts FROM jobs WHERE id = 1");
    s.step();
    EXPECT_EQ(s.text(0), "failed");
    EXPECT_EQ(s.text(1), "lease_expired");
    EXPECT_NE(s.text(2).find("max_lost_attempts"), std::string::npos) << s.text(2);
    EXPECT_EQ(s.integer(3), 5);

    // The attempt history says which attempts were lost.
    json job = StudyCatalog(store_).job(1);
    ASSERT_EQ(job["attempts"].size(), 6u);
    std::vector<bool> lost;
    for (const auto& a : job["attempts"]) lost.push_back(a["lost"].get<bool>());
    EXPECT_EQ(lost, (std::vector<bool>{true, true, true, true, false, true}));
    EXPECT_EQ(job["attempts"][4]["state"], "failed");
    EXPECT_EQ(job["lost_attempts"], 5);
    EXPECT_EQ(job["failures"], 1);

    // A user's retry clears both counts.
    EXPECT_EQ(queue.retry_job(1), "queued");
    EXPECT_EQ(count("SELECT failures + lost_attempts FROM jobs WHERE id = 1"), 0);
}

TEST_F(LostWorkers, ADeterministicFailureFailsAtOnce) {
    JobQueue queue(store_, config_);
    auto claim = queue.claim(kAlice);
    EXPECT_EQ(queue.fail(claim->lease_token, "/run/threads: must lie in [1, 1024]", true).job_state, "failed");
    EXPECT_EQ(count("SELECT COUNT(*) FROM attempts WHERE job_id = 1"), 1);
}

TEST_F(LostWorkers, TransientFailuresBackOffWithGrowingJitteredDelays) {
    store_.exec("UPDATE jobs SET max_failures = 5");   // stored per job at submission
    config_.retry_backoff_s = 10;
    config_.retry_backoff_max_s = 1000;
    clock_.uniforms = {0.0, 1.0, 0.5, 0.25};   // jitter factors 1, 0.5, 0.75, 0.875
    JobQueue queue(store_, config_);
    std::vector<double> delays;
    for (int failure = 1; failure <= 4; ++failure) {
        // Only job 1 is claimed: the others stay queued and untouched.
        auto claim = queue.claim(kAlice, std::nullopt);
        while (claim && claim->job_id != 1) {
            queue.release(claim->lease_token);
            claim = queue.claim(kAlice, std::nullopt);
        }
        ASSERT_TRUE(claim) << failure;
        ASSERT_EQ(queue.fail(claim->lease_token, "flaky", false).job_state, "queued");
        delays.push_back(real("SELECT not_before FROM jobs WHERE id = 1") - clock_.wall);
        // Not claimable before its delay, claimable after it.
        clock_.advance(delays.back() - 0.01);
        for (auto c = queue.claim(kBob); c; c = queue.claim(kBob)) {
            EXPECT_NE(c->job_id, 1) << "claimed during its back-off";
            queue.release(c->lease_token);
            break;
        }
        clock_.advance(0.02);
    }
    // Nominal 10, 20, 40, 80 s, each times 1 - 0.5 u.
    ASSERT_EQ(delays.size(), 4u);
    EXPECT_NEAR(delays[0], 10.0, 1e-6);
    EXPECT_NEAR(delays[1], 10.0, 1e-6);
    EXPECT_NEAR(delays[2], 30.0, 1e-6);
    EXPECT_NEAR(delays[3], 70.0, 1e-6);
    for (std::size_t i = 1; i < delays.size(); ++i) EXPECT_GE(delays[i], delays[i - 1]);
}

TEST_F(LostWorkers, TheSystemClockJittersTheDelaysOfJobsFailedTogether) {
    config_.clock = nullptr;   // the real clock and random source
    config_.retry_backoff_s = 100;
    JobQueue queue(store_, config_);
    std::set<long long> delays_ms;
    while (auto c = queue.claim(kAlice)) {
        queue.fail(c->lease_token, "outage", false);
        Statement s = store_.prepare("SELECT (j.not_before - a.ended_at) * 1000 FROM jobs j"
                                     " JOIN attempts a ON a.id = j.current_attempt_id WHERE j.id = ?");
        s.bind(c->job_id).step();
        double delay_s = s.real(0) / 1000;
        EXPECT_GE(delay_s, 50.0 - 1e-6);
        EXPECT_LE(delay_s, 100.0 + 1e-6);
        delays_ms.insert(std::llround(s.real(0)));
    }
    EXPECT_GE(delays_ms.size(), 3u) << "four jobs failed together come back at the same instant";
}

TEST_F(LostWorkers, AWallClockStepExpiresNoLease) {
    JobQueue queue(store_, config_);
    auto alice = queue.claim(kAlice);
    ASSERT_TRUE(alice);
    clock_.advance(10);
    ASSERT_TRUE(queue.heartbeat(alice->lease_token, std::nullopt).held);

    // An hour forward at once (the monotonic clock moves 1 s): the lease is 29 s from expiring, not expired.
    clock_.wall += 3600;
    clock_.monotonic += 1;
    EXPECT_EQ(queue.requeue_expired(), 0);
    auto bob = queue.claim(kBob);
    ASSERT_TRUE(bob);
    EXPECT_NE(bob->job_id, alice->job_id);
    EXPECT_NEAR(real("SELECT lease_expires_at FROM jobs WHERE id = 1") - clock_.wall, 29.0, 1e-6);
    ASSERT_TRUE(queue.heartbeat(alice->lease_token, std::nullopt).held);

    // An hour back: the lease still ends 30 s after its last heartbeat, not an hour later.
    clock_.wall -= 3600;
    clock_.monotonic += 1;
    EXPECT_EQ(queue.requeue_expired(), 0);
    ASSERT_TRUE(queue.heartbeat(bob->lease_token, std::nullopt).held);   // bob's lease now ends 1 s after alice's
    clock_.advance(29.5);
    EXPECT_EQ(queue.requeue_expired(), 1);   // alice's lease; bob's was shifted too and lives on
    Statement s = store_.prepare("SELECT state FROM attempts WHERE lease_token = ?");
    s.bind(alice->lease_token).step();
    EXPECT_EQ(s.text(0), "lease_expired");
    EXPECT_TRUE(queue.heartbeat(bob->lease_token, std::nullopt).held);
}

TEST_F(LostWorkers, AQueuedRetryKeepsItsDelayAcrossAClockStep) {
    JobQueue queue(store_, config_);
    auto claim = queue.claim(kAlice);
    queue.fail(claim->lease_token, "flaky", false);   // back-off 10 x 0.75 = 7.5 s
    clock_.wall -= 86400;                             // a day back
    clock_.monotonic += 8;
    std::set<std::int64_t> claimed;
    while (auto c = queue.claim(kBob)) claimed.insert(c->job_id);
    EXPECT_TRUE(claimed.count(1)) << "the retry waits a day more after the clock went back";
}

TEST_F(LostWorkers, AWallClockStepNeitherExpiresNorProlongsADiagnosisOrchestratorsLease) {
    MeasuredCatalog(store_).upload({1, testing::small_measured_csv(), "csv", "measured.csv"});
    DiagnosisCatalog(store_).submit(1, testing::quick_diagnosis_options(), std::nullopt);
    // Held as an orchestrator holds it, 30 s from now, with the clock reference read now.
    EXPECT_EQ(JobQueue(store_, config_).requeue_expired(), 0);
    store_.prepare("UPDATE diagnoses SET status = 'running', owner = 'orchestrator:alice', lease_expires_at = ? WHERE id = 1")
        .bind(clock_.wall + config_.lease_s)
        .run();
    std::atomic<bool> stop{true};   // one that takes it up releases it again at its first look
    OrchestratorOptions o{config_, 0.01, [](const std::string&) {}};
    auto owner = [&] {
        Statement s = store_.prepare("SELECT COALESCE(owner, '') FROM diagnoses WHERE id = 1");
        s.step();
        return s.text(0);
    };

    // An hour forward at once (the monotonic clock moves 1 s): 29 s of the lease are left.
    clock_.wall += 3600;
    clock_.monotonic += 1;
    EXPECT_FALSE(DiagnosisOrchestrator(dir_.file("q.db"), o).run_one(stop, 1)) << "the lease is not free";
    EXPECT_EQ(owner(), "orchestrator:alice");
    EXPECT_NEAR(real("SELECT lease_expires_at FROM diagnoses WHERE id = 1") - clock_.wall, 29.0, 1e-6);

    // An hour back: the lease ends 30 s after it was written, not an hour and 30 s.
    clock_.wall -= 3600;
    clock_.monotonic += 1;
    EXPECT_FALSE(DiagnosisOrchestrator(dir_.file("q.db"), o).run_one(stop, 1));
    clock_.advance(28.5);
    EXPECT_TRUE(DiagnosisOrchestrator(dir_.file("q.db"), o).run_one(stop, 1)) << "the lease has expired";
    EXPECT_EQ(count("SELECT resumes FROM diagnoses WHERE id = 1"), 1);
    EXPECT_EQ(owner(), "") << "taken up, then released at the stop";
}

}  // namespace
}  // namespace granary::server
