// Queue semantics on a real database file: atomic claims, leases, stale attempts, retries,
// deterministic failures, cancel and retry, idempotent submission.
#include <gtest/gtest.h>

#include <set>
#include <thread>

#include "common/errors.hpp"
#include "store/queue.hpp"
#include "store/result_store.hpp"
#include "silo/case_json.hpp"
#include "silo/result_json.hpp"
#include "silo/study.hpp"
#include "catalog/study_catalog.hpp"
#include "support/fake_runner.hpp"
#include "support/study_db.hpp"
#include "support/test_env.hpp"

namespace granary::server {
namespace {

using testing::TempDir;
using nlohmann::json;

using testing::kAlice;
using testing::kBob;

QueueConfig fast_config() {
    QueueConfig c;
    c.lease_s = 30;
    c.retry_backoff_s = 0;
    c.max_failures = 3;
    return c;
}

class QueueTest : public ::testing::Test {
protected:
    QueueTest() : store_(dir_.file("q.db")) {}

    std::int64_t submit(const std::string& text, std::optional<std::string> key = std::nullopt) {
        return StudyCatalog(store_).submit({text, "study.json", key}, SubmitPolicy{})["id"].get<std::int64_t>();
    }
    std::string job_state(std::int64_t job) {
        Statement s = store_.prepare("SELECT state FROM jobs WHERE id = ?");
        s.bind(job).step();
        return s.text(0);
    }
    long long count(const std::string& sql) { return testing::store_integer(store_, sql); }
    silo::SiloResult result_of(const Claim& claim) {
        return testing::FakeRunner::result_for(silo::case_from_json(claim.case_json), 42);
    }

    TempDir dir_;
    Store store_;
};

TEST_F(QueueTest, ClaimTakesTheOldestJobUnderANewLease) {
    submit(testing::small_study());
    JobQueue queue(store_, fast_config());
    auto claim = queue.claim(kAlice);
    ASSERT_TRUE(claim);
    EXPECT_EQ(claim->job_id, 1);
    EXPECT_EQ(claim->attempt_number, 1);
    EXPECT_EQ(claim->lease_token.size(), 32u);
    EXPECT_NE(claim->checkpoint_name.find("job1"), std::string::npos);
    EXPECT_EQ(job_state(1), "running");
    EXPECT_EQ(silo::case_from_json(claim->case_json).name, claim->case_json["name"].get<std::string>());
    auto second = queue.claim(kBob);
    ASSERT_TRUE(second);
    EXPECT_EQ(second->job_id, 2);
}

TEST_F(QueueTest, AnEmptyQueueClaimsNothing) {
    JobQueue queue(store_, fast_config());
    EXPECT_FALSE(queue.claim(kAlice));
}

TEST_F(QueueTest, OnlyTheLeaseHolderCanComplete) {
    submit(testing::small_study());
    JobQueue queue(store_, fast_config());
    auto claim = queue.claim(kAlice);
    ASSERT_TRUE(claim);
    EXPECT_FALSE(queue.complete("not-a-token", result_of(*claim)).held);
    auto out = queue.complete(claim->lease_token, result_of(*claim));
    EXPECT_TRUE(out.held);
    EXPECT_EQ(job_state(claim->job_id), "done");
    auto again = queue.complete(claim->lease_token, result_of(*claim));
    EXPECT_FALSE(again.held);
    EXPECT_NE(again.reason.find("already ended"), std::string::npos) << again.reason;
    EXPECT_EQ(count("SELECT COUNT(*) FROM results"), 1);
}

TEST_F(QueueTest, AnExpiredLeaseIsReclaimedAndTheStaleWorkerCannotOverwrite) {
    submit(testing::small_study("s", 1));
    QueueConfig config = fast_config();
    config.lease_s = 0.2;
    JobQueue queue(store_, config);
    auto alice = queue.claim(kAlice);
    ASSERT_TRUE(alice);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    auto bob = queue.claim(kBob);   // expired leases are reaped inside the claim
    ASSERT_TRUE(bob);
    EXPECT_EQ(bob->job_id, alice->job_id);
    EXPECT_EQ(bob->attempt_number, 2);

    auto beat = queue.heartbeat(alice->lease_token, std::nullopt);
    EXPECT_FALSE(beat.held);
    EXPECT_NE(beat.reason.find("lease expired"), std::string::npos) << beat.reason;
    EXPECT_FALSE(queue.complete(alice->lease_token, result_of(*alice)).held);
    EXPECT_FALSE(queue.fail(alice->lease_token, "late", false).held);
    EXPECT_FALSE(queue.release(alice->lease_token).held);

    ASSERT_TRUE(queue.heartbeat(bob->lease_token, std::nullopt).held);
    EXPECT_TRUE(queue.complete(bob->lease_token, result_of(*bob)).held);
    Statement s = store_.prepare("SELECT state FROM attempts WHERE job_id = ? ORDER BY number");
    s.bind(alice->job_id);
    std::vector<std::string> states;
    while (s.step()) states.push_back(s.text(0));
    EXPECT_EQ(states, (std::vector<std::string>{"lease_expired", "succeeded"}));
    EXPECT_EQ(count("SELECT attempt_id FROM results"), bob->attempt_id);
}

TEST_F(QueueTest, HeartbeatsKeepTheLeaseAlive) {
    submit(testing::small_study("s", 1));
    QueueConfig config = fast_config();
    config.lease_s = 1.0;
    JobQueue queue(store_, config);
    auto alice = queue.claim(kAlice);
    for (int i = 0; i < 6; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(250));
        ProgressReport p{"fill", 0.1 * i, 0.01 * i, 100, 5.0, i > 2};
        ASSERT_TRUE(queue.heartbeat(alice->lease_token, p).held);
    }
    EXPECT_EQ(queue.requeue_expired(), 0);
    EXPECT_EQ(count("SELECT resumed_from_checkpoint FROM attempts"), 1);
    EXPECT_EQ(count("SELECT CAST(fraction_done * 10 + 0.5 AS INTEGER) FROM progress"), 5);
}

TEST_F(QueueTest, ALapsedLeaseNobodyReclaimedStillAcceptsItsResult) {
    submit(testing::small_study("s", 1));
    QueueConfig config = fast_config();
    config.lease_s = 0.1;
    JobQueue queue(store_, config);
    auto alice = queue.claim(kAlice);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    // The lease holder keeps it until someone else takes the job: the work is not wasted.
    EXPECT_TRUE(queue.complete(alice->lease_token, result_of(*alice)).held);
}

TEST_F(QueueTest, TransientFailuresAreRetriedUpToTheLimitThenFailedWithTheError) {
    submit(testing::small_study("s", 1));
    JobQueue queue(store_, fast_config());
    for (int attempt = 1; attempt <= 3; ++attempt) {
        auto claim = queue.claim(kAlice);
        ASSERT_TRUE(claim) << attempt;
        EXPECT_EQ(claim->job_id, 1);
        EXPECT_EQ(claim->attempt_number, attempt);
        auto out = queue.fail(claim->lease_token, "disk full " + std::to_string(attempt), false);
        EXPECT_EQ(out.job_state, attempt < 3 ? "queued" : "failed");
    }
    Statement s = store_.prepare("SELECT state, failures, last_error, error_kind FROM jobs WHERE id = 1");
    s.step();
    EXPECT_EQ(s.text(0), "failed");
    EXPECT_EQ(s.integer(1), 3);
    EXPECT_EQ(s.text(2), "disk full 3");
    EXPECT_EQ(s.text(3), "transient");
    auto next = queue.claim(kAlice);
    ASSERT_TRUE(next);
    EXPECT_EQ(next->job_id, 2);
}

TEST_F(QueueTest, ARetryWaitsForItsBackoff) {
    submit(testing::small_study("s", 1));
    QueueConfig config = fast_config();
    config.retry_backoff_s = 1.5;
    JobQueue queue(store_, config);
    auto first = queue.claim(kAlice);
    queue.fail(first->lease_token, "oops", false);
    // Job 1 is backing off: the next claim takes job 2.
    auto second = queue.claim(kAlice);
    ASSERT_TRUE(second);
    EXPECT_EQ(second->job_id, 2);
    std::this_thread::sleep_for(std::chrono::milliseconds(1700));
    std::set<std::int64_t> later;
    while (auto c = queue.claim(kAlice)) later.insert(c->job_id);
    EXPECT_TRUE(later.count(1));
}

TEST_F(QueueTest, DeterministicFailuresAreNotRetried) {
    submit(testing::small_study("s", 1));
    JobQueue queue(store_, fast_config());
    auto claim = queue.claim(kAlice);
    EXPECT_EQ(queue.fail(claim->lease_token, "/particles/fill_mass_kg: too large", true).job_state, "failed");
    Statement s = store_.prepare("SELECT error_kind, failures FROM jobs WHERE id = ?");
    s.bind(claim->job_id).step();
    EXPECT_EQ(s.text(0), "deterministic");
    EXPECT_EQ(s.integer(1), 1);
}

TEST_F(QueueTest, ReleaseGivesTheJobBackWithoutCountingAFailure) {
    submit(testing::small_study("s", 1));
    JobQueue queue(store_, fast_config());
    auto first = queue.claim(kAlice);
    EXPECT_EQ(queue.release(first->lease_token).job_state, "queued");
    auto second = queue.claim(kBob);
    ASSERT_TRUE(second);
    EXPECT_EQ(second->job_id, first->job_id);
    EXPECT_EQ(second->checkpoint_name, first->checkpoint_name);   // so it resumes from the checkpoint
    EXPECT_EQ(count("SELECT failures FROM jobs WHERE id = 1"), 0);
    EXPECT_EQ(count("SELECT COUNT(*) FROM attempts WHERE state = 'interrupted'"), 1);
}

TEST_F(QueueTest, CancellingARunningJobRevokesItsLeaseAndRetryRequeuesIt) {
    submit(testing::small_study("s", 1));
    JobQueue queue(store_, fast_config());
    auto claim = queue.claim(kAlice);
    EXPECT_EQ(queue.cancel_job(claim->job_id), "cancelled");
    EXPECT_EQ(queue.cancel_job(claim->job_id), "cancelled");   // harmless twice
    auto beat = queue.heartbeat(claim->lease_token, std::nullopt);
    EXPECT_FALSE(beat.held);
    EXPECT_NE(beat.reason.find("cancelled"), std::string::npos);
    EXPECT_FALSE(queue.complete(claim->lease_token, result_of(*claim)).held);
    EXPECT_EQ(queue.retry_job(claim->job_id), "queued");
    auto again = queue.claim(kBob);
    ASSERT_TRUE(again);
    EXPECT_EQ(again->job_id, claim->job_id);
    EXPECT_TRUE(queue.complete(again->lease_token, result_of(*again)).held);
    try {
        queue.cancel_job(claim->job_id);
        FAIL();
    } catch (const ServiceError& e) {
        EXPECT_EQ(e.kind, ErrorKind::conflict);
        EXPECT_EQ(e.field, "state");
    }
    EXPECT_THROW(queue.retry_job(claim->job_id), ServiceError);   // done jobs are not re-run
    EXPECT_THROW(queue.cancel_job(999), ServiceError);
}

TEST_F(QueueTest, StudyWideCancelAndRetry) {
    auto study = submit(testing::small_study());
    JobQueue queue(store_, fast_config());
    auto claim = queue.claim(kAlice);
    queue.complete(claim->lease_token, result_of(*claim));
    EXPECT_EQ(queue.cancel_study(study), 7);
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE state = 'cancelled'"), 7);
    EXPECT_EQ(queue.retry_study(study), 7);
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE state = 'queued'"), 7);
    EXPECT_THROW(queue.cancel_study(99), ServiceError);
}

TEST_F(QueueTest, ThreadsRacingOnOneFileTakeEveryJobExactlyOnce) {
    submit(testing::small_study("a", 3));   // 12 jobs
    submit(testing::small_study("b", 3));   // 12 more
    std::mutex mutex;
    std::vector<std::int64_t> taken;
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&, t] {
            Store own(dir_.file("q.db"));
            JobQueue queue(own, fast_config());
            WorkerIdentity who{"w" + std::to_string(t), "h", "x"};
            while (auto claim = queue.claim(who)) {
                {
                    std::lock_guard lock(mutex);
                    taken.push_back(claim->job_id);
                }
                queue.complete(claim->lease_token, testing::FakeRunner::result_for(silo::case_from_json(claim->case_json), 1));
            }
        });
    for (auto& t : threads) t.join();
    std::set<std::int64_t> unique(taken.begin(), taken.end());
    EXPECT_EQ(taken.size(), 24u);
    EXPECT_EQ(unique.size(), 24u);
    EXPECT_EQ(count("SELECT COUNT(*) FROM attempts"), 24);
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE state = 'done'"), 24);
}

TEST_F(QueueTest, TheSameIdempotencyKeyCreatesTheStudyOnce) {
    StudyCatalog catalog(store_);
    auto first = catalog.submit({testing::small_study(), "s.json", "key-1"}, SubmitPolicy{});
    auto second = catalog.submit({testing::small_study(), "s.json", "key-1"}, SubmitPolicy{});
    EXPECT_TRUE(first["created"].get<bool>());
    EXPECT_FALSE(second["created"].get<bool>());
    EXPECT_EQ(first["id"], second["id"]);
    EXPECT_EQ(count("SELECT COUNT(*) FROM studies"), 1);
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs"), 8);
    try {
        catalog.submit({testing::small_study("other"), "s.json", "key-1"}, SubmitPolicy{});
        FAIL() << "a key reused for another file was accepted";
    } catch (const ServiceError& e) {
        EXPECT_EQ(e.kind, ErrorKind::conflict);
        EXPECT_EQ(e.field, "Idempotency-Key");
    }
    catalog.submit({testing::small_study(), "s.json", std::nullopt}, SubmitPolicy{});
    EXPECT_EQ(count("SELECT COUNT(*) FROM studies"), 2);   // no key: a deliberate second study
}

TEST_F(QueueTest, ABadStudyIsRefusedWithItsFieldAndWritesNothing) {
    json study = testing::small_study_json();
    study["matrix"]["diameter_ratio"] = {2.16, 0.9};
    try {
        StudyCatalog(store_).submit({study.dump(), "s.json", "k"}, SubmitPolicy{});
        FAIL();
    } catch (const ServiceError& e) {
        EXPECT_EQ(e.kind, ErrorKind::bad_request);
        EXPECT_NE(e.field.find("diameter_ratio"), std::string::npos) << e.field;
        EXPECT_FALSE(e.reason.empty());
    }
    EXPECT_EQ(count("SELECT COUNT(*) FROM studies"), 0);
}

TEST_F(QueueTest, AStoredResultLoadsBackExactly) {
    submit(testing::small_study("s", 1));
    JobQueue queue(store_, fast_config());
    auto claim = queue.claim(kAlice);
    silo::SiloResult original = result_of(*claim);
    original.series.back().discharged_kg[0] = 0.1 + 0.2;   // bit patterns that do not print short
    ASSERT_TRUE(queue.complete(claim->lease_token, original).held);
    auto loaded = ResultStore(store_).load(claim->job_id);
    ASSERT_TRUE(loaded);
    EXPECT_EQ(silo::result_to_json(*loaded), silo::result_to_json(original));
    EXPECT_EQ(count("SELECT COUNT(*) FROM time_samples"), static_cast<long long>(original.series.size()));
    EXPECT_EQ(count("SELECT COUNT(*) FROM segregation_samples"), static_cast<long long>(original.segregation.size()));
}

}  // namespace
}  // namespace granary::server
