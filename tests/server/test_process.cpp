// Real processes: several granary-worker(-fake) processes racing on one queue, SIGKILL and
// SIGTERM mid-job, a server restarted mid-study, the CLI's exit codes, and what listens where.
#include <gtest/gtest.h>

#include <set>

#include "store/queue.hpp"
#include "store/result_store.hpp"
#include "catalog/study_catalog.hpp"
#include "silo/case_json.hpp"
#include "silo/result_json.hpp"
#include "silo/study.hpp"
#include "support/fake_runner.hpp"
#include "support/study_db.hpp"
#include "support/test_env.hpp"
#include "version.hpp"

namespace granary::testing {
namespace {

using nlohmann::json;

std::map<std::string, std::string> fake_env(const TempDir& dir, int steps, double step_s) {
    return {{"GRANARY_FAKE_STEPS", std::to_string(steps)},
            {"GRANARY_FAKE_STEP_S", std::to_string(step_s)},
            {"GRANARY_FAKE_LOG", dir.file("fake.log")}};
}

void expect_every_job_ran_once(const std::string& db, const TempDir& dir, int jobs) {
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'done'"), jobs);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM results"), jobs);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts"), jobs);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts WHERE state = 'succeeded'"), jobs);
    auto starts = fake_starts(dir.file("fake.log"));
    std::set<std::pair<std::string, int>> unique;
    for (const auto& s : starts) unique.insert({s.name, s.replicate});
    EXPECT_EQ(starts.size(), static_cast<std::size_t>(jobs));
    EXPECT_EQ(unique.size(), static_cast<std::size_t>(jobs));
}

// A --once worker that finishes what killed workers left; it must end cleanly.
void finish_with_a_rescuer(std::vector<std::string> argv, const TempDir& dir,
                           const std::map<std::string, std::string>& env) {
    argv.push_back("--once");
    Child rescuer(argv, dir.file("rescuer.log"), env);
    auto code = rescuer.wait(60);
    ASSERT_TRUE(code) << rescuer.log();
    EXPECT_EQ(*code, 0) << rescuer.log();
}

// Job 1's case, after checking that its stored result is bit-identical to an uninterrupted fake
// run of it: resuming from checkpoints must not change a result.
silo::SiloCase expect_job_one_as_if_uninterrupted(const std::string& db, int steps) {
    server::Store store(db);
    server::Statement c = store.prepare("SELECT case_json FROM jobs WHERE id = 1");
    c.step();
    silo::SiloCase the_case = silo::case_from_json(json::parse(c.text(0)));
    EXPECT_EQ(silo::result_to_json(*server::ResultStore(store).load(1)),
              silo::result_to_json(FakeRunner({steps, 0, ""})(the_case, {})));
    return the_case;
}

class RacingWorkers : public ::testing::TestWithParam<int> {};

TEST_P(RacingWorkers, OnOneDatabaseFileEveryJobRunsExactlyOnce) {
    TempDir dir;
    const std::string db = dir.file("race.db");
    submit_to_db(db, small_study("race", 4));   // 16 jobs
    std::vector<std::unique_ptr<Child>> workers;
    for (int i = 0; i < GetParam(); ++i)
        workers.push_back(std::make_unique<Child>(
            std::vector<std::string>{fake_worker_binary(), "--db", db, "--once", "--poll", "0.05", "--worker-id",
                                     "racer" + std::to_string(i)},
            dir.file("worker" + std::to_string(i) + ".log"), fake_env(dir, 5, 0.01)));
    for (auto& w : workers) {
        auto code = w->wait(60);
        ASSERT_TRUE(code) << w->log();
        EXPECT_EQ(*code, 0) << w->log();
    }
    expect_every_job_ran_once(db, dir, 16);
    // The work was shared, not done by one process while the others idled.
    EXPECT_GE(db_count(db, "SELECT COUNT(DISTINCT worker_id) FROM attempts"), 2);
}

INSTANTIATE_TEST_SUITE_P(TwoToFour, RacingWorkers, ::testing::Values(2, 3, 4));

TEST(Processes, WorkersOnOtherMachinesShareOneQueueThroughTheServer) {
    TempDir dir;
    ServerProcess server(dir, dir.file("served.db"));
    auto submit = loopback_client(server.port(), ServerProcess::kToken)
                      .Post("/api/studies", small_study("served", 3), "application/json");   // 12 jobs
    ASSERT_TRUE(submit);
    ASSERT_EQ(submit->status, 201) << submit->body;
    std::vector<std::unique_ptr<Child>> workers;
    for (int i = 0; i < 3; ++i)
        workers.push_back(std::make_unique<Child>(
            std::vector<std::string>{fake_worker_binary(), "--server", server.url(), "--once", "--checkpoint-dir",
                                     dir.file("ckpt" + std::to_string(i))},
            dir.file("worker" + std::to_string(i) + ".log"),
            [&] {
                auto env = fake_env(dir, 5, 0.01);
                env["GRANARY_TOKEN"] = ServerProcess::kToken;
                return env;
            }()));
    for (auto& w : workers) {
        auto code = w->wait(60);
        ASSERT_TRUE(code) << w->log();
        EXPECT_EQ(*code, 0) << w->log();
    }
    expect_every_job_ran_once(dir.file("served.db"), dir, 12);
}

TEST(Processes, AWorkerKilledMidJobLosesNothingAndTheResumedResultIsIdentical) {
    TempDir dir;
    const std::string db = dir.file("kill.db");
    submit_to_db(db, small_study("kill", 1));   // 4 jobs
    const int steps = 80;
    auto env = fake_env(dir, steps, 0.02);      // 1.6 s per job
    std::vector<std::string> common{"--db", db, "--lease", "1", "--checkpoint-every", "0.05", "--poll", "0.05"};

    std::vector<std::string> argv{fake_worker_binary()};
    argv.insert(argv.end(), common.begin(), common.end());
    Child victim(argv, dir.file("victim.log"), env);
    ASSERT_TRUE(wait_until([&] { return db_count(db, "SELECT COUNT(*) FROM progress WHERE job_id = 1 AND fraction_done > 0.4") > 0; }, 30))
        << victim.log();
    const std::string checkpoint_dir = server::checkpoint_dir_for(db);
    ASSERT_FALSE(fs::is_empty(checkpoint_dir));
    victim.signal(SIGKILL);
    ASSERT_TRUE(victim.wait(10));

    ASSERT_NO_FATAL_FAILURE(finish_with_a_rescuer(argv, dir, env));

    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'done'"), 4);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM results"), 4);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts WHERE job_id = 1"), 2);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts WHERE job_id = 1 AND number = 1 AND state = 'lease_expired'"), 1);
    EXPECT_EQ(db_count(db, "SELECT resumed_from_checkpoint FROM attempts WHERE job_id = 1 AND number = 2"), 1);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts WHERE job_id <> 1"), 3);

    // The job resumed past its start, and its result equals an uninterrupted run of the same case.
    const silo::SiloCase the_case = expect_job_one_as_if_uninterrupted(db, steps);
    std::vector<int> first_steps;
    for (const auto& s : fake_starts(dir.file("fake.log")))
        if (s.name == the_case.name && s.replicate == the_case.replicate) first_steps.push_back(s.step);
    ASSERT_EQ(first_steps.size(), 2u);
    EXPECT_EQ(first_steps[0], 0);
    EXPECT_GT(first_steps[1], steps * 4 / 10 - 2);
    EXPECT_TRUE(fs::is_empty(checkpoint_dir));
}

TEST(Processes, AJobWhoseWorkersAreKilledMoreOftenThanMaxFailuresStillSucceedsOnce) {
    TempDir dir;
    const std::string db = dir.file("lost.db");
    json one_job = small_study_json("lost", 1);
    one_job["matrix"] = {{"diameter_ratio", {2.16}}, {"fines_fraction", {0.1}}};
    submit_to_db(db, one_job.dump());   // max_failures 3 (the default)
    const int steps = 100;
    auto env = fake_env(dir, steps, 0.02);   // 2 s uninterrupted
    std::vector<std::string> argv{fake_worker_binary(), "--db", db, "--lease", "1", "--checkpoint-every", "0.05",
                                  "--poll", "0.05"};

    // kill -9 three times in a row, each victim a little further on (it resumes from the checkpoint).
    for (int kill = 1; kill <= 3; ++kill) {
        Child victim(argv, dir.file("victim" + std::to_string(kill) + ".log"), env);
        const std::string beyond = "SELECT COUNT(*) FROM progress p JOIN attempts a ON a.id = p.attempt_id"
                                   " WHERE a.number = " + std::to_string(kill) +
                                   " AND p.fraction_done > " + std::to_string(0.2 * kill);
        ASSERT_TRUE(wait_until([&] { return db_count(db, beyond) > 0; }, 30)) << victim.log();
        victim.signal(SIGKILL);
        ASSERT_TRUE(victim.wait(10));
    }
    ASSERT_NO_FATAL_FAILURE(finish_with_a_rescuer(argv, dir, env));

    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'done'"), 1);
    EXPECT_EQ(db_count(db, "SELECT failures FROM jobs"), 0);
    EXPECT_EQ(db_count(db, "SELECT lost_attempts FROM jobs"), 3);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts WHERE state = 'lease_expired'"), 3);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts WHERE state = 'succeeded'"), 1);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM results"), 1);

    // Bit-identical to an uninterrupted run, and each attempt went on from where the last stopped.
    expect_job_one_as_if_uninterrupted(db, steps);
    std::vector<int> first_steps;
    for (const auto& s : fake_starts(dir.file("fake.log"))) first_steps.push_back(s.step);
    ASSERT_EQ(first_steps.size(), 4u);
    for (std::size_t i = 1; i < first_steps.size(); ++i) EXPECT_GT(first_steps[i], first_steps[i - 1]);
    server::Store store(db);
    json job = server::StudyCatalog(store).job(1);
    std::vector<bool> lost;
    for (const auto& a : job["attempts"]) lost.push_back(a["lost"].get<bool>());
    EXPECT_EQ(lost, (std::vector<bool>{true, true, true, false}));
}

TEST(Processes, GranaryRunRefusesAStudyThatCouldNeverFinishNamingTheField) {
    TempDir dir;
    struct Bad {
        std::string pointer;
        json value;
    };
    for (const Bad& b : std::vector<Bad>{{"/run/threads", 100000},
                                        {"/run/time_step_s", 4.9e-324},
                                        {"/run/max_discharge_time_s", 1.79e308},
                                        {"/particles/fill_mass_kg", 4.9e-324}}) {
        json study = small_study_json("never", 1);
        study[json::json_pointer(b.pointer)] = b.value;
        write_text(dir.file("never.json"), study.dump());
        auto r = run_command({client_binary(), "run", dir.file("never.json"), "--db", dir.file("never.db"), "--out",
                              dir.file("out")},
                             dir.file("run.log"), 30);
        EXPECT_EQ(r.code, 3) << r.output;
        EXPECT_NE(r.output.find(b.pointer), std::string::npos) << r.output;
    }
    // Over the cost limit it is told: the default, or one given on the command line.
    write_text(dir.file("ok.json"), small_study("tight", 1));
    auto tight = run_command({client_binary(), "run", dir.file("ok.json"), "--db", dir.file("never.db"), "--out",
                              dir.file("out"), "--max-particle-steps", "1000"},
                             dir.file("tight.log"), 30);
    EXPECT_EQ(tight.code, 3) << tight.output;
    EXPECT_NE(tight.output.find("max_particle_steps"), std::string::npos) << tight.output;
    EXPECT_EQ(db_count(dir.file("never.db"), "SELECT COUNT(*) FROM studies"), 0);
}

TEST(Processes, SigtermCheckpointsReleasesTheJobAndExitsCleanly) {
    TempDir dir;
    const std::string db = dir.file("term.db");
    submit_to_db(db, small_study("term", 1));
    auto env = fake_env(dir, 200, 0.02);   // 4 s per job
    Child worker({fake_worker_binary(), "--db", db, "--checkpoint-every", "30"}, dir.file("w.log"), env);
    ASSERT_TRUE(wait_until([&] { return db_count(db, "SELECT COUNT(*) FROM progress WHERE fraction_done > 0.1") > 0; }, 30));
    worker.signal(SIGTERM);
    auto code = worker.wait(15);
    ASSERT_TRUE(code) << worker.log();
    EXPECT_EQ(*code, 0) << worker.log();
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'queued'"), 4);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts WHERE state = 'interrupted'"), 1);
    EXPECT_EQ(db_count(db, "SELECT SUM(failures) FROM jobs"), 0);
    // The stop itself wrote a checkpoint (the periodic one is 30 s away).
    EXPECT_FALSE(fs::is_empty(server::checkpoint_dir_for(db)));
}

TEST(Processes, AServerRestartedMidStudyKeepsItsStateAndTheStudyFinishes) {
    TempDir dir;
    const std::string db = dir.file("restart.db");
    ServerProcess server(dir, db);
    auto writer = loopback_client(server.port(), ServerProcess::kToken);
    auto submit = writer.Post("/api/studies", small_study("restart", 2), "application/json");   // 8 jobs
    ASSERT_EQ(submit->status, 201);
    auto env = fake_env(dir, 10, 0.03);
    env["GRANARY_TOKEN"] = ServerProcess::kToken;
    Child worker({fake_worker_binary(), "--server", server.url(), "--poll", "0.1", "--checkpoint-dir", dir.file("ckpt")},
                 dir.file("worker.log"), env);
    auto done = [&] {
        auto res = loopback_client(server.port()).Get("/api/studies/1");
        return res && res->status == 200 ? json::parse(res->body)["counts"]["done"].get<int>() : -1;
    };
    ASSERT_TRUE(wait_until([&] { return done() >= 2; }, 30)) << worker.log();
    server.stop();
    const long long done_at_stop = db_count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'done'");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));   // the worker finds nobody there
    server.start(server.port());
    EXPECT_GE(done(), done_at_stop);
    ASSERT_TRUE(wait_until([&] { return done() == 8; }, 60)) << worker.log();
    auto study = json::parse(loopback_client(server.port()).Get("/api/studies/1")->body);
    EXPECT_EQ(study["name"], "restart");
    EXPECT_EQ(study["jobs_total"], 8);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM results"), 8);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts WHERE state = 'succeeded'"), 8);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM studies"), 1);
    worker.signal(SIGTERM);
    EXPECT_EQ(worker.wait(15).value_or(-1), 0) << worker.log();
}

// Local addresses of listening TCP sockets on a port, from /proc/net/tcp{,6} (hex as the kernel writes it).
std::vector<std::string> listening_addresses(int port) {
    std::vector<std::string> out;
    char port_hex[8];
    std::snprintf(port_hex, sizeof port_hex, "%04X", port);
    for (const char* file : {"/proc/net/tcp", "/proc/net/tcp6"}) {
        std::istringstream lines(read_text(file));
        std::string line;
        std::getline(lines, line);   // header
        while (std::getline(lines, line)) {
            std::istringstream f(line);
            std::string slot, local, remote, state;
            f >> slot >> local >> remote >> state;
            auto colon = local.find(':');
            if (state == "0A" && local.substr(colon + 1) == port_hex) out.push_back(local.substr(0, colon));
        }
    }
    return out;
}

TEST(Processes, TheServerListensOnLoopbackOnlyByDefault) {
    TempDir dir;
    ServerProcess server(dir, dir.file("net.db"));
    auto addresses = listening_addresses(server.port());
    ASSERT_FALSE(addresses.empty());
    for (const auto& a : addresses) EXPECT_EQ(a, "0100007F") << "listening on a non-loopback address";   // 127.0.0.1
}

TEST(Processes, BinariesCarryTheirSchemaAndRunFromAnyDirectory) {
    TempDir dir, elsewhere;
    auto r = run_command({fake_worker_binary(), "--db", dir.file("any.db"), "--once"}, dir.file("w.log"), 30, {},
                         elsewhere.path().string());
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(db_count(dir.file("any.db"), "SELECT MAX(version) FROM schema_version"),
              server::Store::latest_schema_version());
}

TEST(Processes, TheClientReportsWithClearExitCodes) {
    TempDir dir;
    ServerProcess server(dir, dir.file("cli.db"));
    write_text(dir.file("small.json"), small_study("cli", 1));
    json bad = small_study_json("bad");
    bad["matrix"]["fines_fraction"] = {1.2};
    write_text(dir.file("bad.json"), bad.dump());
    const std::string granary = client_binary();
    std::map<std::string, std::string> env{{"GRANARY_SERVER", server.url()}, {"GRANARY_TOKEN", ServerProcess::kToken}};
    auto run = [&](std::vector<std::string> args, std::map<std::string, std::string> e) {
        args.insert(args.begin(), granary);
        return run_command(args, dir.file("cli-" + server::random_hex(4) + ".log"), 30, e);
    };

    auto submitted = run({"submit", dir.file("small.json")}, env);
    EXPECT_EQ(submitted.code, 0) << submitted.output;
    EXPECT_NE(submitted.output.find("study 1 (cli)"), std::string::npos) << submitted.output;
    auto twice = run({"submit", dir.file("small.json"), "--key", "same"}, env);
    auto thrice = run({"submit", dir.file("small.json"), "--key", "same", "--json"}, env);
    EXPECT_EQ(thrice.code, 0);
    EXPECT_NE(thrice.output.find("\"created\": false"), std::string::npos) << thrice.output;

    auto rejected = run({"submit", dir.file("bad.json")}, env);
    EXPECT_EQ(rejected.code, 3) << rejected.output;
    EXPECT_NE(rejected.output.find("fines_fraction"), std::string::npos) << rejected.output;

    auto no_token = run({"submit", dir.file("small.json")}, {{"GRANARY_SERVER", server.url()}});
    EXPECT_EQ(no_token.code, 3) << no_token.output;
    EXPECT_NE(no_token.output.find("Authorization"), std::string::npos) << no_token.output;

    auto status = run({"status"}, env);
    EXPECT_EQ(status.code, 0);
    EXPECT_NE(status.output.find("cli"), std::string::npos) << status.output;
    auto one = run({"status", "1"}, env);
    EXPECT_EQ(one.code, 0);
    EXPECT_NE(one.output.find("queued"), std::string::npos) << one.output;
    auto no_study = run({"status", "99"}, env);
    EXPECT_EQ(no_study.code, 4);
    // What the user asked about in words; the field (study_id) is for programs, in the JSON.
    EXPECT_EQ(no_study.output, "granary: no study 99\n");
    EXPECT_EQ(run({"status", "x"}, env).code, 2);
    EXPECT_EQ(run({"frobnicate"}, env).code, 2);
    EXPECT_EQ(run({"cancel", "2"}, env).code, 0);
    auto cancelled = run({"job", "2"}, env);
    EXPECT_NE(cancelled.output.find("cancelled"), std::string::npos) << cancelled.output;
    EXPECT_EQ(run({"retry", "2"}, env).code, 0);
    EXPECT_EQ(run({"retry", "2"}, env).code, 3);   // queued: nothing to retry
    auto csv = run({"results", "1", "--csv"}, env);
    EXPECT_EQ(csv.code, 0);
    EXPECT_EQ(csv.output.rfind("kind,case,replicate,diameter_ratio", 0), 0u) << csv.output;
    EXPECT_EQ(run({"status", "--db", dir.file("cli.db"), "1"}, {}).code, 0);

    auto unreachable = run({"status"}, {{"GRANARY_SERVER", "http://127.0.0.1:1"}});
    EXPECT_EQ(unreachable.code, 5) << unreachable.output;
    (void)twice;
}

// -h/--help on every command, --version, "--" ends options, unknown options refused naming them,
// ranges as written, and a missing study in words, for each program.
TEST(Processes, EveryProgramFollowsTheUsualCommandLineConventions) {
    TempDir dir;
    auto run = [&](const std::string& program, std::vector<std::string> args) {
        args.insert(args.begin(), program);
        return run_command(args, dir.file("cli-" + server::random_hex(4) + ".log"), 30, {{"GRANARY_SERVER", ""}},
                           dir.path().string());
    };
    const std::string granary = client_binary();
    for (const std::string& program : {granary, server_binary(), worker_binary()}) {
        auto version = run(program, {"--version"});
        EXPECT_EQ(version.code, 0) << version.output;
        const std::string name = fs::path(program).filename().string();
        EXPECT_EQ(version.output, name + " " + granary_version() + " (commit " + granary_commit() + ")\n");
        auto help = run(program, {"-h"});
        EXPECT_EQ(help.code, 0) << help.output;
        EXPECT_NE(help.output.find("Usage: " + name), std::string::npos) << help.output;
        auto unknown = run(program, {"--colour", "red"});
        EXPECT_EQ(unknown.code, 2) << unknown.output;
        EXPECT_NE(unknown.output.find("unknown option --colour"), std::string::npos) << unknown.output;
    }
    for (const std::vector<std::string>& command :
         {std::vector<std::string>{"run", "--help"}, {"results", "-h"}, {"worker", "--help"}, {"measured", "upload", "-h"},
          {"diagnose", "--help"}, {"status", "--help"}}) {
        auto help = run(granary, command);
        EXPECT_EQ(help.code, 0) << help.output;
        EXPECT_NE(help.output.find("Usage: granary " + command[0]), std::string::npos) << help.output;
    }

    // -d is no option of results: refused, not taken for the study id.
    auto dash_d = run(granary, {"results", "1", "-d", "x"});
    EXPECT_EQ(dash_d.code, 2) << dash_d.output;
    EXPECT_NE(dash_d.output.find("granary results: unknown option -d"), std::string::npos) << dash_d.output;

    // Ranges as written, the option named.
    auto lease = run(granary, {"worker", "--db", dir.file("w.db"), "--lease", "0"});
    EXPECT_EQ(lease.code, 2) << lease.output;
    EXPECT_NE(lease.output.find("--lease: must be a number from 1 to 86400, not '0'"), std::string::npos) << lease.output;
    EXPECT_EQ(lease.output.find(".000000"), std::string::npos) << lease.output;
    auto port = run(server_binary(), {"--port", "70000"});
    EXPECT_EQ(port.code, 2) << port.output;
    EXPECT_NE(port.output.find("--port: must be an integer from 0 to 65535, not '70000'"), std::string::npos)
        << port.output;
    auto no_value = run(granary, {"run", "x.json", "--lease"});
    EXPECT_EQ(no_value.code, 2) << no_value.output;
    EXPECT_NE(no_value.output.find("--lease needs a value"), std::string::npos) << no_value.output;

    // "--" ends the options: a study file whose name starts with dashes.
    write_text(dir.file("--odd.json"), small_study("odd", 1));
    auto odd = run(granary, {"submit", "--db", dir.file("local.db"), "--", "--odd.json"});
    EXPECT_EQ(odd.code, 0) << odd.output;
    EXPECT_NE(odd.output.find("study 1 (odd)"), std::string::npos) << odd.output;

    auto no_study = run(granary, {"results", "99", "--db", dir.file("local.db")});
    EXPECT_EQ(no_study.code, 4) << no_study.output;
    EXPECT_EQ(no_study.output, "granary: no study 99\n");
    auto no_job = run(granary, {"cancel", "99", "--db", dir.file("local.db")});
    EXPECT_EQ(no_job.code, 4) << no_job.output;
    EXPECT_EQ(no_job.output, "granary: no job 99\n");
}

}  // namespace
}  // namespace granary::testing
