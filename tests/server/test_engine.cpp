// The service with the real engine: "granary run" end to end, then a real granary-worker
// killed mid-run whose job resumes from its checkpoint to the same result as the
// uninterrupted run. Needs a working silo::run_silo_case; GRANARY_SKIP_ENGINE_TESTS=1 skips it.
#include <gtest/gtest.h>

#include "store/result_store.hpp"
#include "silo/result_json.hpp"
#include "silo/study.hpp"
#include "support/study_db.hpp"
#include "support/test_env.hpp"
#include "support/tiny_study.hpp"

namespace granary::testing {
namespace {

using nlohmann::json;

json stored_result(const std::string& db) {
    server::Store store(db);
    auto result = server::ResultStore(store).load(1);
    if (!result) throw std::runtime_error("no result in " + db);
    json j = silo::result_to_json(*result);
    j.erase("wall_seconds");   // the one field that measures the machine, not the physics
    return j;
}

TEST(RealEngine, GranaryRunEndToEndAndAKilledWorkerResumesToTheSameResult) {
    if (std::getenv("GRANARY_SKIP_ENGINE_TESTS")) GTEST_SKIP() << "GRANARY_SKIP_ENGINE_TESTS is set";
    TempDir dir;
    write_text(dir.file("tiny.json"), kTinyStudy);

    // 1. The embedded mode: local database, in-process worker, results table and files.
    const std::string run_db = dir.file("run.db"), out = dir.file("out");
    auto first = run_command({client_binary(), "run", dir.file("tiny.json"), "--db", run_db, "--out", out},
                             dir.file("run1.log"), 1000);   // hang guards, not timings: a loaded machine is slow
    ASSERT_EQ(first.code, 0) << first.output;
    EXPECT_NE(first.output.find("FLOW RATE"), std::string::npos) << first.output;
    EXPECT_NE(first.output.find("mono"), std::string::npos) << first.output;
    for (const char* file : {"results.json", "results.csv", "segregation.csv", "plots/discharge.svg",
                             "plots/segregation.svg", "plots/flowrate.svg", "timeseries/mono_r0.csv"})
        EXPECT_TRUE(fs::exists(fs::path(out) / file)) << file;
    json results = json::parse(read_text(out + "/results.json"));
    const json& job = results["jobs"][0];
    EXPECT_EQ(job["state"], "done");
    EXPECT_EQ(job["provenance"]["study_file"], "tiny.json");
    EXPECT_EQ(job["provenance"]["seed"], 7);
    EXPECT_FALSE(job["provenance"]["engine_version"].get<std::string>().empty());
    EXPECT_TRUE(results["results"]["cases"][0]["flow_rate_kg_s"]["mean"].is_number());
    EXPECT_EQ(read_text(out + "/plots/discharge.svg").rfind("<svg", 0), 0u);

    // The same file against the same database is the same study: nothing runs again.
    auto again = run_command({client_binary(), "run", dir.file("tiny.json"), "--db", run_db, "--out", out},
                             dir.file("run2.log"), 60);
    ASSERT_EQ(again.code, 0) << again.output;
    EXPECT_NE(again.output.find("resumed"), std::string::npos) << again.output;
    EXPECT_EQ(db_count(run_db, "SELECT COUNT(*) FROM attempts"), 1);
    EXPECT_EQ(db_count(run_db, "SELECT COUNT(*) FROM studies"), 1);
    EXPECT_EQ(run_command({client_binary(), "run", dir.file("missing.json")}, dir.file("run3.log"), 30).code, 2);

    // 2. The same case on real worker processes: SIGKILL mid-run, re-claimed after the lease.
    const std::string db = dir.file("kill.db");
    submit_to_db(db, kTinyStudy);
    std::vector<std::string> argv{worker_binary(), "--db", db, "--lease", "2", "--checkpoint-every", "0.2",
                                  "--progress-every", "0.1", "--poll", "0.1"};
    Child victim(argv, dir.file("victim.log"));
    const std::string checkpoints = server::checkpoint_dir_for(db);
    bool finished = false;  // (then there is nothing left to kill: fail now, not at the hang guard)
    bool interruptible = wait_until(
        [&] {
            finished = db_count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'done'") > 0;
            return finished ||
                   (db_count(db, "SELECT COUNT(*) FROM progress WHERE fraction_done >= 0.2 AND phase <> 'done'") > 0 &&
                    fs::exists(checkpoints) && !fs::is_empty(checkpoints));
        },
        1000, 0.05) && !finished;
    ASSERT_TRUE(interruptible) << "the job finished (or never checkpointed) before it could be killed:\n"
                               << victim.log();
    victim.signal(SIGKILL);
    ASSERT_TRUE(victim.wait(10));
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM results"), 0);

    argv.push_back("--once");
    auto rescue = run_command(argv, dir.file("rescuer.log"), 1000);
    ASSERT_EQ(rescue.code, 0) << rescue.output;
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'done'"), 1);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts WHERE number = 1 AND state = 'lease_expired'"), 1);
    EXPECT_EQ(db_count(db, "SELECT resumed_from_checkpoint FROM attempts WHERE number = 2 AND state = 'succeeded'"), 1);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM results"), 1);
    EXPECT_TRUE(fs::is_empty(checkpoints));
    EXPECT_EQ(stored_result(db), stored_result(run_db));
}

}  // namespace
}  // namespace granary::testing
