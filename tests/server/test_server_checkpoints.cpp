// Checkpoints through the server (POST /api/worker/checkpoint, …/fetch): a --server worker
// stopped by SIGTERM uploads its checkpoint and releases the job; a worker on "another machine"
// (its own, empty checkpoint folder) downloads it and resumes, bit-identical to a run that never
// stopped. Also where an attempt ran (Slurm ids, CPUs, memory), and the refusal of a database on
// a network file system.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>

#include "common/digest.hpp"
#include "common/sha256.hpp"
#include "common/errors.hpp"
#include "jobs/http_job_source.hpp"
#include "jobs/wire.hpp"
#include "store/file_system_check.hpp"
#include "store/result_store.hpp"
#include "silo/silo_run.hpp"
#include "silo/result_json.hpp"
#include "silo/study.hpp"
#include "support/in_process_server.hpp"
#include "support/study_db.hpp"
#include "support/test_env.hpp"
#include "support/tiny_study.hpp"
#include "jobs/worker_host.hpp"

namespace granary::testing {
namespace {

using nlohmann::json;

httplib::Result post_checkpoint(httplib::Client& client, const std::string& token, const std::string& bytes,
                                const std::string& sha, const std::string& size) {
    httplib::Headers h{{"X-Granary-Lease-Token", token}, {"X-Granary-Sha256", sha}, {"X-Granary-Size-Bytes", size}};
    return client.Post("/api/worker/checkpoint", h, bytes, "application/octet-stream");
}

json claim(httplib::Client& client, const json& who) {
    return body_json(client.Post("/api/worker/claim", who.dump(), "application/json"))["claim"];
}

TEST(ServerCheckpoints, RouteKeepsTheLatestPerJobChecksLeaseHashAndSizeAndForgetsItWhenDone) {
    TempDir dir;
    const std::string db = dir.file("q.db");
    submit_to_db(db, small_study("ck", 1));
    server::ApiConfig config = InProcessServer::default_config();
    config.max_checkpoint_bytes = 4096;
    InProcessServer srv(db, config);
    auto w = srv.writer();
    auto r = srv.reader();
    const json who{{"worker_id", "w1"}, {"host", "node7"}, {"engine_version", "v"}};
    json c = claim(w, who);
    ASSERT_TRUE(c.is_object());
    EXPECT_TRUE(c["checkpoint"].is_null());
    const std::string token = c["lease_token"], first(1000, 'a'), second(2000, 'b');

    // Refusals change nothing: wrong hash, wrong size, too large, no header, a stale lease, no token.
    auto res = post_checkpoint(w, token, first, server::sha256_hex("other"), "1000");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 400);
    EXPECT_EQ(body_json(res)["error"]["field"], "X-Granary-Sha256");
    res = post_checkpoint(w, token, first, server::sha256_hex(first), "999");
    EXPECT_EQ(res->status, 400);
    EXPECT_EQ(body_json(res)["error"]["field"], "X-Granary-Size-Bytes");
    const std::string big(5000, 'c');
    res = post_checkpoint(w, token, big, server::sha256_hex(big), "5000");
    EXPECT_EQ(res->status, 413);
    EXPECT_NE(body_json(res)["error"]["reason"].get<std::string>().find("max_checkpoint_bytes"), std::string::npos);
    res = w.Post("/api/worker/checkpoint", first, "application/octet-stream");
    EXPECT_EQ(res->status, 400);
    res = post_checkpoint(w, "0123456789abcdef0123456789abcdef", first, server::sha256_hex(first), "1000");
    EXPECT_EQ(res->status, 409);
    res = post_checkpoint(r, token, first, server::sha256_hex(first), "1000");
    EXPECT_EQ(res->status, 401);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM job_checkpoints"), 0);
    res = w.Post("/api/worker/checkpoint/fetch", json{{"lease_token", token}}.dump(), "application/json");
    EXPECT_EQ(res->status, 404);

    // The latest one is kept; the next claim announces it and its holder may fetch it.
    for (const std::string* bytes : {&first, &second}) {
        res = post_checkpoint(w, token, *bytes, server::sha256_hex(*bytes), std::to_string(bytes->size()));
        ASSERT_EQ(res->status, 200) << res->body;
    }
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM job_checkpoints"), 1);
    json job = body_json(r.Get("/api/jobs/" + std::to_string(c["job_id"].get<int>())));
    EXPECT_EQ(job["checkpoint"]["size_bytes"], 2000);
    EXPECT_EQ(job["checkpoint"]["sha256"], server::sha256_hex(second));
    ASSERT_EQ(w.Post("/api/worker/release", json{{"lease_token", token}}.dump(), "application/json")->status, 200);
    res = w.Post("/api/worker/checkpoint/fetch", json{{"lease_token", token}}.dump(), "application/json");
    EXPECT_EQ(res->status, 409);   // a released lease fetches nothing

    json again = claim(w, who);
    ASSERT_EQ(again["job_id"], c["job_id"]);
    EXPECT_EQ(again["checkpoint"]["sha256"], server::sha256_hex(second));
    EXPECT_EQ(again["checkpoint"]["size_bytes"], 2000);
    res = w.Post("/api/worker/checkpoint/fetch", json{{"lease_token", again["lease_token"]}}.dump(), "application/json");
    ASSERT_EQ(res->status, 200);
    EXPECT_EQ(res->body, second);
    EXPECT_EQ(res->get_header_value("X-Granary-Sha256"), server::sha256_hex(second));

    // Done: nothing is left to resume.
    silo::SiloResult result;
    ASSERT_EQ(w.Post("/api/worker/complete",
                     json{{"lease_token", again["lease_token"]}, {"result", silo::result_to_json(result)}}.dump(),
                     "application/json")
                  ->status,
              200);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM job_checkpoints"), 0);
}

// The worker's side of the route: a checkpoint of several 1 MiB chunks goes up from an open file
// and comes back into a file, byte for byte; a download longer than its claim announced is
// abandoned and leaves no file; a wrong hash is refused and keeps the stored one.
TEST(ServerCheckpoints, TheWorkersSourceStreamsACheckpointBothWaysAndRefusesMoreThanAnnounced) {
    TempDir dir;
    const std::string db = dir.file("q.db");
    submit_to_db(db, small_study("ck", 1));
    server::ApiConfig config = InProcessServer::default_config();
    config.max_checkpoint_bytes = 8 << 20;
    InProcessServer srv(db, config);
    server::HttpJobSource source(srv.url(), InProcessServer::kToken, 20);
    std::optional<server::Claim> c = source.claim(server::WorkerIdentity{"w1", "node7", "v"}).claim;
    ASSERT_TRUE(c);

    std::string bytes((std::size_t{5} << 20) / 2 + 777, '\0');
    std::mt19937 random(5);
    for (char& b : bytes) b = static_cast<char>(random());
    const std::string upload_path = dir.file("up.ckpt"), fetched_path = dir.file("down.ckpt");
    {
        std::ofstream out(upload_path, std::ios::binary);
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    }
    std::ifstream in(upload_path, std::ios::binary);
    const server::FileDigest digest = server::sha256_of_stream(in);
    ASSERT_EQ(digest.size_bytes, bytes.size());
    in.clear();
    in.seekg(0);
    EXPECT_TRUE(source.store_checkpoint(c->lease_token, server::CheckpointUpload{in, digest}).held);
    json job = body_json(srv.reader().Get("/api/jobs/" + std::to_string(c->job_id)));
    EXPECT_EQ(job["checkpoint"]["size_bytes"].get<std::uint64_t>(), bytes.size());
    EXPECT_EQ(job["checkpoint"]["sha256"], server::sha256_hex(bytes));

    server::FileDigest wrong = digest;
    wrong.sha256 = server::sha256_hex("other");
    in.clear();
    in.seekg(0);
    EXPECT_THROW(source.store_checkpoint(c->lease_token, server::CheckpointUpload{in, wrong}), server::SourceRefused);
    job = body_json(srv.reader().Get("/api/jobs/" + std::to_string(c->job_id)));
    EXPECT_EQ(job["checkpoint"]["sha256"], server::sha256_hex(bytes));

    bool found = false;
    EXPECT_TRUE(source.fetch_checkpoint(c->lease_token, fetched_path, bytes.size(), found).held);
    ASSERT_TRUE(found);
    EXPECT_EQ(server::sha256_of_file(fetched_path).sha256, server::sha256_hex(bytes));

    std::remove(fetched_path.c_str());
    EXPECT_THROW(source.fetch_checkpoint(c->lease_token, fetched_path, bytes.size() - 1, found), server::SourceRefused);
    EXPECT_FALSE(std::ifstream(fetched_path).good()) << "a partial download was left behind";
}

// A claim names the worker's checkpoint file; one from a hostile server that names a path
// (outside the checkpoint folder) is refused, naming the field.
TEST(ServerCheckpoints, AClaimWhoseCheckpointNameIsAPathIsRefused) {
    json claim_json{{"job_id", 1},        {"study_id", 1},        {"attempt_id", 1},
                    {"attempt", 1},       {"lease_token", "t"},   {"lease_s", 30.0},
                    {"case", json::object()}, {"checkpoint_name", "abc-job1.ckpt"}, {"checkpoint", nullptr}};
    EXPECT_EQ(server::wire::claim_from_json(claim_json).checkpoint_name, "abc-job1.ckpt");
    for (const char* name : {"../../etc/cron.d/x", "/etc/passwd", "..", ".hidden", "a/b.ckpt", "", "a\\b"}) {
        claim_json["checkpoint_name"] = name;
        try {
            server::wire::claim_from_json(claim_json);
            ADD_FAILURE() << "accepted checkpoint_name " << name;
        } catch (const server::ServiceError& e) {
            EXPECT_NE(e.field.find("checkpoint_name"), std::string::npos) << e.field;
        }
    }
}

TEST(ServerCheckpoints, ClaimStoresWhereTheAttemptRanAndRefusesValuesOutOfBounds) {
    TempDir dir;
    const std::string db = dir.file("q.db");
    submit_to_db(db, small_study("hosts", 1));
    InProcessServer srv(db);
    auto w = srv.writer();
    json who{{"worker_id", "w1"}, {"host", "node7"}, {"engine_version", "v"}, {"slurm_job_id", 4294967296LL}};
    auto res = w.Post("/api/worker/claim", who.dump(), "application/json");
    EXPECT_EQ(res->status, 400);
    EXPECT_EQ(body_json(res)["error"]["field"], "/slurm_job_id");
    who["slurm_job_id"] = 1201;
    who["cpus"] = 0;
    EXPECT_EQ(w.Post("/api/worker/claim", who.dump(), "application/json")->status, 400);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts"), 0);
    who.update({{"cpus", 8}, {"slurm_array_job_id", 1200}, {"slurm_array_task_id", 3}, {"memory_bytes", 1LL << 34}});
    json c = claim(w, who);
    ASSERT_TRUE(c.is_object());
    json job = body_json(srv.reader().Get("/api/jobs/" + std::to_string(c["job_id"].get<int>())));
    const json& a = job["attempts"][0];
    EXPECT_EQ(a["host"], "node7");
    EXPECT_EQ(a["slurm"], (json{{"job_id", 1201}, {"array_job_id", 1200}, {"array_task_id", 3}}));
    EXPECT_EQ(a["cpus"], 8);
    EXPECT_EQ(a["memory_bytes"], 1LL << 34);
}

TEST(WorkerHost, ReadsSlurmIdsCpusAndMemoryAndIgnoresWhatIsNotAPlainNumberInBounds) {
    std::map<std::string, std::string> env{{"SLURM_JOB_ID", "1201"},        {"SLURM_ARRAY_JOB_ID", "1200"},
                                           {"SLURM_ARRAY_TASK_ID", "0"},    {"SLURM_CPUS_PER_TASK", "4"},
                                           {"SLURM_MEM_PER_CPU", "2048"}};
    auto lookup = [&](const char* name) -> std::optional<std::string> {
        auto it = env.find(name);
        return it == env.end() ? std::nullopt : std::optional<std::string>(it->second);
    };
    server::WorkerHost h = server::worker_host(lookup);
    EXPECT_EQ(h.slurm_job_id, 1201);
    EXPECT_EQ(h.slurm_array_job_id, 1200);
    EXPECT_EQ(h.slurm_array_task_id, 0);
    EXPECT_EQ(h.cpus, 4);
    EXPECT_EQ(h.memory_bytes, 4LL * 2048 << 20);

    env = {{"SLURM_JOB_ID", "12; rm -rf /"}, {"SLURM_ARRAY_JOB_ID", "-3"}, {"SLURM_ARRAY_TASK_ID", "99999999999999999999"},
           {"SLURM_CPUS_PER_TASK", " 4"}, {"SLURM_MEM_PER_NODE", "0x10"}};
    std::vector<std::string> notes;
    h = server::worker_host(lookup, [&](const std::string& line) { notes.push_back(line); });
    EXPECT_FALSE(h.slurm_job_id);
    EXPECT_FALSE(h.slurm_array_job_id);
    EXPECT_FALSE(h.slurm_array_task_id);
    ASSERT_TRUE(h.cpus);   // from the affinity mask instead
    EXPECT_GE(*h.cpus, 1);
    ASSERT_TRUE(h.memory_bytes);   // the machine's instead
    EXPECT_GT(*h.memory_bytes, 1LL << 20);
    EXPECT_EQ(notes.size(), 5u);
    for (const auto& n : notes) EXPECT_EQ(n.find("rm -rf"), std::string::npos) << n;   // the value is not echoed
    EXPECT_EQ(server::parse_bounded_decimal("4294967295", 1, server::kMaxSlurmId), 4294967295LL);
    EXPECT_FALSE(server::parse_bounded_decimal("4294967296", 1, server::kMaxSlurmId));
    EXPECT_FALSE(server::parse_bounded_decimal("", 0, 10));
}

TEST(FileSystemCheck, RefusesADatabaseOnANetworkFileSystemAndWarnsOnFuse) {
    using server::FileSystemKind;
    EXPECT_EQ(server::classify_file_system(0x6969).kind, FileSystemKind::network);   // NFS
    EXPECT_EQ(server::classify_file_system(0x6969).name, "NFS");
    EXPECT_EQ(server::classify_file_system(0xFF534D42).name, "CIFS");
    EXPECT_EQ(server::classify_file_system(0xFE534D42).name, "SMB2");
    EXPECT_EQ(server::classify_file_system(0x0BD00BD0).name, "Lustre");
    EXPECT_EQ(server::classify_file_system(0x65735546).kind, FileSystemKind::unknown);   // FUSE
    EXPECT_EQ(server::classify_file_system(0xEF53).kind, FileSystemKind::local);        // ext4
    EXPECT_EQ(server::classify_file_system(0x58465342).kind, FileSystemKind::local);    // XFS
    EXPECT_EQ(server::classify_file_system(0x01021994).kind, FileSystemKind::local);    // tmpfs

    std::vector<std::string> warnings;
    auto warn = [&](const std::string& w) { warnings.push_back(w); };
    auto on = [](unsigned long type) { return [type](const std::string&) { return std::optional<unsigned long>(type); }; };
    try {
        server::check_database_file_system("/mnt/home/granary.db", warn, on(0x6969));
        ADD_FAILURE() << "a database on NFS was accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("network file system (NFS)"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("/mnt/home/granary.db"), std::string::npos) << e.what();
    }
    server::check_database_file_system("/mnt/sshfs/granary.db", warn, on(0x65735546));
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("FUSE"), std::string::npos);
    server::check_database_file_system("/var/lib/granary.db", warn, on(0xEF53));
    EXPECT_EQ(warnings.size(), 1u);

    // This machine's temporary folder is local: the real check passes it.
    TempDir dir;
    EXPECT_NO_THROW(server::check_database_file_system(dir.file("granary.db"), warn));
}

json stored_result(const std::string& db, std::int64_t job) {
    server::Store store(db);
    auto result = server::ResultStore(store).load(job);
    if (!result) throw std::runtime_error("no result for job " + std::to_string(job));
    json j = silo::result_to_json(*result);
    j.erase("wall_seconds");
    return j;
}

TEST(ServerCheckpoints, SigtermedWorkerHandsItsCheckpointToTheServerAndAnotherMachineResumesBitIdentical) {
    if (std::getenv("GRANARY_SKIP_ENGINE_TESTS")) GTEST_SKIP() << "GRANARY_SKIP_ENGINE_TESTS is set";
    TempDir dir;
    const std::string db = dir.file("server.db");
    ServerProcess srv(dir, db);
    auto w = loopback_client(srv.port(), ServerProcess::kToken);
    ASSERT_EQ(w.Post("/api/studies", kTinyStudy, "application/json")->status, 201);

    // The first machine: a Slurm task, stopped by SIGTERM halfway (checkpoints only on the signal).
    const std::string here = dir.file("node-a"), there = dir.file("node-b");
    std::vector<std::string> argv{worker_binary(), "--server", srv.url(), "--checkpoint-every", "1000",
                                  "--progress-every", "0.1", "--poll", "0.1"};
    argv.insert(argv.end(), {"--checkpoint-dir", here});
    Child victim(argv, dir.file("victim.log"),
                 {{"GRANARY_TOKEN", ServerProcess::kToken}, {"SLURM_JOB_ID", "501"}, {"SLURM_ARRAY_JOB_ID", "500"},
                  {"SLURM_ARRAY_TASK_ID", "1"}, {"SLURM_CPUS_PER_TASK", "2"}, {"SLURM_MEM_PER_NODE", "3072"}});
    bool finished = false;
    bool halfway = wait_until(
        [&] {
            json j = body_json(loopback_client(srv.port()).Get("/api/jobs/1"));
            finished = j["state"] == "done";
            return finished || (j["progress"].is_object() && j["progress"]["fraction_done"].get<double>() >= 0.3);
        },
        600, 0.05) && !finished;
    ASSERT_TRUE(halfway) << "the job finished before it could be stopped:\n" << victim.log();
    const auto signalled = std::chrono::steady_clock::now();
    victim.signal(SIGTERM);
    ASSERT_TRUE(wait_until([&] { return db_count(db, "SELECT COUNT(*) FROM attempts WHERE state = 'interrupted'") == 1; },
                           30, 0.005))
        << victim.log();
    const double to_release = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
    auto code = victim.wait(30);
    const double to_exit = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
    ASSERT_EQ(code, 0) << victim.log();
    std::printf("SIGTERM to release %.3f s, to exit %.3f s (Slurm's KillWait default: 30 s)\n", to_release, to_exit);
    EXPECT_LT(to_exit, 10.0) << "a worker must be gone well within Slurm's grace period:\n" << victim.log();
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM job_checkpoints"), 1);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'queued'"), 1);
    EXPECT_NE(victim.log().find("checkpoint uploaded"), std::string::npos) << victim.log();
    EXPECT_TRUE(fs::is_empty(here)) << "the handed-over checkpoint stays behind on the first machine";

    // Another machine, with nothing of the first one's: it fetches the checkpoint and resumes.
    argv.back() = there;
    argv.push_back("--once");
    auto rescue = run_command(argv, dir.file("rescuer.log"), 600,
                              {{"GRANARY_TOKEN", ServerProcess::kToken}, {"SLURM_JOB_ID", "5x"}});
    ASSERT_EQ(rescue.code, 0) << rescue.output;
    EXPECT_NE(rescue.output.find("fetched its checkpoint"), std::string::npos) << rescue.output;
    EXPECT_NE(rescue.output.find("SLURM_JOB_ID ignored"), std::string::npos) << rescue.output;
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM job_checkpoints"), 0);
    EXPECT_TRUE(fs::is_empty(there));
    json job = body_json(loopback_client(srv.port()).Get("/api/jobs/1"));
    ASSERT_EQ(job["attempts"].size(), 2u) << job.dump(2);
    const json &first = job["attempts"][0], &second = job["attempts"][1];
    EXPECT_EQ(first["state"], "interrupted");
    EXPECT_EQ(first["slurm"], (json{{"job_id", 501}, {"array_job_id", 500}, {"array_task_id", 1}}));
    EXPECT_EQ(first["cpus"], 2);
    EXPECT_EQ(first["memory_bytes"], 3072LL << 20);
    EXPECT_EQ(second["state"], "succeeded");
    EXPECT_TRUE(second["resumed_from_checkpoint"].get<bool>());
    EXPECT_TRUE(second["slurm"].is_null());
    EXPECT_TRUE(job["checkpoint"].is_null());
    auto shown = run_command({client_binary(), "job", "1", "--server", srv.url()}, dir.file("job.log"), 30);
    EXPECT_NE(shown.output.find("slurm 501 (500_1), 2 cpu, 3.0 GiB"), std::string::npos) << shown.output;

    // Bit-identical to the same case run without a stop.
    silo::SiloCase c = silo::parse_study(json::parse(kTinyStudy)).cases[0];
    json direct = silo::result_to_json(silo::run_silo_case(c));
    direct.erase("wall_seconds");
    srv.stop();
    EXPECT_EQ(stored_result(db, 1), direct);
}

}  // namespace
}  // namespace granary::testing
