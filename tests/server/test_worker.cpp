// The worker loop in-process, on a real database file, with the fake runner: outcomes,
// stop -> checkpoint -> release -> resume, cancellation reaching a running job.
#include <gtest/gtest.h>

#include <thread>

#include "jobs/local_job_source.hpp"
#include "store/queue.hpp"
#include "store/result_store.hpp"
#include "silo/case_json.hpp"
#include "silo/result_json.hpp"
#include "silo/study.hpp"
#include "catalog/study_catalog.hpp"
#include "support/fake_runner.hpp"
#include "support/study_db.hpp"
#include "support/test_env.hpp"
#include "jobs/worker.hpp"

namespace granary::server {
namespace {

using testing::FakeRunner;
using testing::FakeRunnerOptions;
using testing::TempDir;
using nlohmann::json;

class WorkerTest : public ::testing::Test {
protected:
    WorkerTest() : store_(dir_.file("w.db")) {
        config_.retry_backoff_s = 0;
        config_.lease_s = 5;
    }

    std::int64_t submit(const json& study) {
        return StudyCatalog(store_).submit({study.dump(), "s.json", std::nullopt}, SubmitPolicy{})["id"].get<std::int64_t>();
    }
    WorkerOptions options() {
        WorkerOptions o;
        o.checkpoint_dir = checkpoint_dir_for(dir_.file("w.db"));
        o.checkpoint_every_s = 0.01;
        o.heartbeat_every_s = 0.05;
        o.idle_poll_s = 0.02;
        o.exit_when_drained = true;
        o.log = [](const std::string&) {};
        return o;
    }
    WorkerStats run_worker(const CaseRunner& runner, WorkerOptions o, std::atomic<bool>& stop) {
        LocalJobSource source(dir_.file("w.db"), config_);
        Worker worker(source, runner, {"w1", "h", "v1"}, std::move(o), stop);
        return worker.run();
    }
    long long count(const std::string& sql) { return testing::store_integer(store_, sql); }

    TempDir dir_;
    Store store_;
    QueueConfig config_;
};

TEST_F(WorkerTest, RunsEveryJobAndStoresItsResult) {
    submit(testing::small_study_json("s", 1));
    std::atomic<bool> stop{false};
    auto stats = run_worker(FakeRunner({5, 0.001, ""}), options(), stop);
    EXPECT_EQ(stats.completed, 4);
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE state = 'done'"), 4);
    EXPECT_EQ(count("SELECT COUNT(*) FROM results"), 4);
    EXPECT_EQ(count("SELECT COUNT(*) FROM attempts WHERE engine_version = 'v1' AND host = 'h'"), 4);
    // Checkpoints of finished jobs are removed.
    EXPECT_TRUE(std::filesystem::is_empty(checkpoint_dir_for(dir_.file("w.db"))));
}

TEST_F(WorkerTest, ABadCaseFailsAtOnceAndAFlakyOneAfterItsRetries) {
    json study = testing::small_study_json("s", 1);
    study.erase("matrix");
    study["cases"] = {{{"name", "bad_one"}}, {{"name", "flaky_one"}}, {{"name", "fine"}}};
    submit(study);
    std::atomic<bool> stop{false};
    auto stats = run_worker(FakeRunner({3, 0.001, ""}), options(), stop);
    EXPECT_EQ(stats.completed, 1);
    EXPECT_EQ(stats.failed, 1 + config_.max_failures);
    Statement s = store_.prepare("SELECT case_name, state, failures, error_kind, last_error FROM jobs ORDER BY id");
    s.step();
    EXPECT_EQ(s.text(0), "bad_one");
    EXPECT_EQ(s.text(1), "failed");
    EXPECT_EQ(s.integer(2), 1);
    EXPECT_EQ(s.text(3), "deterministic");
    EXPECT_NE(s.text(4).find("this case is bad"), std::string::npos);
    s.step();
    EXPECT_EQ(s.text(0), "flaky_one");
    EXPECT_EQ(s.text(1), "failed");
    EXPECT_EQ(s.integer(2), config_.max_failures);
    EXPECT_EQ(s.text(3), "transient");
    s.step();
    EXPECT_EQ(s.text(1), "done");
}

TEST_F(WorkerTest, AStopCheckpointsReleasesAndTheNextRunResumesToTheSameResult) {
    submit(testing::small_study_json("s", 1));
    std::string log = dir_.file("fake.log");
    FakeRunner slow({40, 0.01, log});

    // Reference: the first case, uninterrupted, without checkpoints.
    Claim first;
    {
        JobQueue queue(store_, config_);
        first = *queue.claim({"peek", "h", "v"});
        queue.release(first.lease_token);
    }
    silo::SiloCase c = silo::case_from_json(first.case_json);
    json reference = silo::result_to_json(FakeRunner({40, 0, ""})(c, {}));

    std::atomic<bool> stop{false};
    std::thread stopper([&] {
        testing::wait_until([&] { return count("SELECT COUNT(*) FROM progress WHERE fraction_done > 0.3") > 0; }, 20);
        stop = true;
    });
    auto stats = run_worker(slow, options(), stop);
    stopper.join();
    EXPECT_EQ(stats.released, 1);
    EXPECT_EQ(stats.completed, 0);
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE state = 'queued'"), 4);
    EXPECT_EQ(count("SELECT failures FROM jobs WHERE id = 1"), 0);

    stop = false;
    auto rest = run_worker(slow, options(), stop);
    EXPECT_EQ(rest.completed, 4);
    auto stored = ResultStore(store_).load(first.job_id);
    ASSERT_TRUE(stored);
    EXPECT_EQ(silo::result_to_json(*stored), reference);
    EXPECT_EQ(count("SELECT resumed_from_checkpoint FROM attempts WHERE job_id = 1 AND state = 'succeeded'"), 1);
    // The resumed run started past step 0.
    std::istringstream lines(testing::read_text(log));
    std::string name;
    int replicate = 0, step = 0, pid = 0;
    std::vector<int> starts;
    while (lines >> name >> replicate >> step >> pid)
        if (name == c.name) starts.push_back(step);
    ASSERT_EQ(starts.size(), 2u);
    EXPECT_EQ(starts[0], 0);
    EXPECT_GT(starts[1], 10);
}

TEST_F(WorkerTest, CancellingARunningJobStopsItsRunner) {
    json study = testing::small_study_json("s", 1);
    study.erase("matrix");
    study["cases"] = {{{"name", "only"}}};
    submit(study);
    std::atomic<bool> stop{false};
    std::thread canceller([&] {
        testing::wait_until([&] { return count("SELECT COUNT(*) FROM jobs WHERE state = 'running'") > 0; }, 20);
        Store own(dir_.file("w.db"));
        JobQueue(own, config_).cancel_job(1);
    });
    auto started = std::chrono::steady_clock::now();
    auto stats = run_worker(FakeRunner({1000, 0.01, ""}), options(), stop);   // 10 s unless stopped
    canceller.join();
    EXPECT_EQ(stats.lost, 1);
    EXPECT_EQ(stats.completed, 0);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(), 6.0);
    Statement s = store_.prepare("SELECT state FROM jobs WHERE id = 1");
    s.step();
    EXPECT_EQ(s.text(0), "cancelled");
}

TEST_F(WorkerTest, AnUnreachableSourceIsRetriedNotFatal) {
    class DownSource : public JobSource {
    public:
        int claims = 0;
        ClaimOutcome claim(const WorkerIdentity&) override {
            ++claims;
            throw SourceUnavailable("connection refused");
        }
        LeaseOutcome heartbeat(const std::string&, const std::optional<ProgressReport>&) override { return {}; }
        LeaseOutcome complete(const std::string&, const silo::SiloResult&) override { return {}; }
        LeaseOutcome fail(const std::string&, const std::string&, bool) override { return {}; }
        LeaseOutcome release(const std::string&) override { return {}; }
        std::optional<std::string> mesh(const std::string&) override { throw SourceUnavailable("connection refused"); }
        std::string describe() const override { return "nowhere"; }
    } source;
    std::atomic<bool> stop{false};
    WorkerOptions o = options();
    o.exit_when_drained = false;
    std::thread stopper([&] {
        testing::wait_until([&] { return source.claims >= 3; }, 10);
        stop = true;
    });
    Worker worker(source, FakeRunner(), {"w", "h", "v"}, o, stop);
    worker.run();
    stopper.join();
    EXPECT_GE(source.claims, 3);
}

}  // namespace
}  // namespace granary::server
