// Meshes travel with a study as content, never as host paths: refusal of paths over HTTP,
// upload checks, references that must exist, workers that fetch by hash and check it, the
// client's reading of a study file's own mesh files, and a mesh by hash running bit-identical
// to the same mesh read from its file.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <numbers>
#include <thread>

#include "dem/mesh_wall.hpp"
#include "dem/stl_reader.hpp"
#include "common/errors.hpp"
#include "jobs/http_job_source.hpp"
#include "jobs/local_job_source.hpp"
#include "catalog/mesh_catalog.hpp"
#include "catalog/mesh_files.hpp"
#include "store/result_store.hpp"
#include "silo/result_json.hpp"
#include "silo/silo_run.hpp"
#include "silo/study.hpp"
#include "catalog/study_catalog.hpp"
#include "support/fake_runner.hpp"
#include "support/in_process_server.hpp"
#include "support/study_db.hpp"
#include "support/test_env.hpp"
#include "jobs/worker.hpp"

namespace granary::testing {
namespace {

using nlohmann::json;

// The thesis hopper as an ASCII STL (what bench/write_silo_stl writes), 24 facets around.
std::string hopper_stl_text(const TempDir& dir, double scale = 1.0) {
    const double R = 0.075 * scale, r_out = 0.0145 * scale, z_out = -(R - r_out) / std::tan(35.0 * std::numbers::pi / 180);
    const std::string path = dir.file("hopper-" + std::to_string(scale) + ".stl");
    dem::write_stl_ascii(path, dem::make_silo_mesh(R, 0.0, 0.2165 * scale, r_out, z_out, 24).hopper, "hopper");
    return read_text(path);
}

std::string base64(const std::string& bytes) {
    static const char* const digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
        unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
        if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
        if (i + 2 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 2]);
        out += digits[v >> 18 & 63];
        out += digits[v >> 12 & 63];
        out += i + 1 < bytes.size() ? digits[v >> 6 & 63] : '=';
        out += i + 2 < bytes.size() ? digits[v & 63] : '=';
    }
    return out;
}

json study_with_hopper(const json& hopper) {
    json s = small_study_json("meshed", 1);
    s["run"]["scale_geometry"] = false;
    s["geometry"]["hopper_stl"] = hopper;
    return s;
}

json error_of(const httplib::Result& res) { return body_json(res)["error"]; }

TEST(Meshes, AStudyNamingAHostPathIsRefusedOverHttpAndCreatesNothing) {
    TempDir dir;
    const std::string db = dir.file("m.db");
    InProcessServer server(db);
    auto client = server.writer();
    // What a worker must never open: a secret, a device that never ends, a FIFO that never
    // answers, a symlink to a secret, a relative path.
    const std::string fifo = dir.file("fifo.stl"), link = dir.file("link.stl");
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    fs::create_symlink("/etc/shadow", link);
    for (const std::string& path : {std::string("/etc/shadow"), std::string("/dev/zero"), fifo, link,
                                    std::string("/proc/self/environ"), std::string("hopper.stl")}) {
        auto res = client.Post("/api/studies", study_with_hopper(path).dump(), "application/json");
        ASSERT_TRUE(res);
        EXPECT_EQ(res->status, 400) << path;
        EXPECT_EQ(error_of(res)["field"], "/geometry/hopper_stl") << path;
        EXPECT_NE(error_of(res)["reason"].get<std::string>().find("never by a path"), std::string::npos);
    }
    auto res = client.Post("/api/studies", study_with_hopper({{"path", "/etc/shadow"}, {"unit", "mm"}}).dump(),
                           "application/json");
    EXPECT_EQ(res->status, 400);
    EXPECT_EQ(error_of(res)["field"], "/geometry/hopper_stl/path");
    json in_case = study_with_hopper(nullptr);
    in_case["cases"] = json::parse(R"([{"geometry": {"bin_stl": "/dev/zero"}}])");
    res = client.Post("/api/studies", in_case.dump(), "application/json");
    EXPECT_EQ(res->status, 400);
    EXPECT_EQ(error_of(res)["field"], "/cases/0/geometry/bin_stl");
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM studies"), 0);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM jobs"), 0);
}

TEST(Meshes, AStudyNamingAnUnknownHashIsRefusedByItsField) {
    TempDir dir;
    const std::string db = dir.file("m.db");
    InProcessServer server(db);
    auto res = server.writer().Post("/api/studies", study_with_hopper({{"sha256", std::string(64, 'e')}}).dump(),
                                    "application/json");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 400);
    EXPECT_EQ(error_of(res)["field"], "/geometry/hopper_stl/sha256");
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM studies"), 0);
}

TEST(Meshes, OversizedOrMalformedUploadsAreRefusedByField) {
    TempDir dir;
    const std::string db = dir.file("m.db");
    server::ApiConfig config = InProcessServer::default_config();
    config.meshes.max_mesh_bytes = 4096;
    InProcessServer server(db, config);
    auto client = server.writer();

    auto res = client.Post("/api/meshes", std::string(5000, ' '), "model/stl");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 413);
    EXPECT_EQ(error_of(res)["field"], "body");
    const std::string secret = "solid x\nGRANARY_TOKEN=hunter2 and more\n";
    res = client.Post("/api/meshes", secret, "model/stl");
    EXPECT_EQ(res->status, 400);
    EXPECT_EQ(error_of(res)["field"], "body");
    EXPECT_EQ(res->body.find("hunter2"), std::string::npos) << res->body;
    EXPECT_EQ(res->body.find("GRANARY_TOKEN"), std::string::npos) << res->body;
    res = client.Post("/api/meshes", "", "model/stl");
    EXPECT_EQ(res->status, 400);
    res = server.reader().Post("/api/meshes", hopper_stl_text(dir), "model/stl");   // no token
    EXPECT_EQ(res->status, 401);

    // Inline content is checked the same way, by its field in the study.
    res = client.Post("/api/studies", study_with_hopper({{"stl_base64", "not base64!"}}).dump(), "application/json");
    EXPECT_EQ(res->status, 400);
    EXPECT_EQ(error_of(res)["field"], "/geometry/hopper_stl/stl_base64");
    res = client.Post("/api/studies", study_with_hopper({{"stl_base64", base64(secret)}}).dump(), "application/json");
    EXPECT_EQ(res->status, 400);
    EXPECT_EQ(error_of(res)["field"], "/geometry/hopper_stl/stl_base64");
    EXPECT_EQ(res->body.find("hunter2"), std::string::npos) << res->body;
    res = client.Post("/api/studies", study_with_hopper({{"stl_base64", base64(std::string(6000, 'a'))}}).dump(),
                      "application/json");
    EXPECT_EQ(res->status, 413);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM meshes"), 0);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM studies"), 0);
}

TEST(Meshes, AnUploadIsStoredByHashServedBackAndInlineContentBecomesAReference) {
    TempDir dir;
    const std::string db = dir.file("m.db");
    InProcessServer server(db);
    auto client = server.writer();
    const std::string stl = hopper_stl_text(dir);
    const std::string sha = server::sha256_hex(stl);

    auto res = client.Post("/api/meshes", stl, "model/stl");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 201) << res->body;
    EXPECT_EQ(body_json(res)["sha256"], sha);
    EXPECT_EQ(body_json(res)["triangles"], dem::parse_stl(stl, "hopper").size());
    EXPECT_EQ(client.Post("/api/meshes", stl, "model/stl")->status, 200);   // the same content, once
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM meshes"), 1);
    auto got = server.reader().Get(("/api/meshes/" + sha).c_str());
    EXPECT_EQ(got->status, 200);
    EXPECT_EQ(got->body, stl);
    EXPECT_EQ(server.reader().Get(("/api/meshes/" + std::string(64, 'f')).c_str())->status, 404);
    EXPECT_EQ(server.reader().Get("/api/meshes/not-a-hash")->status, 400);

    // Inline, in mm: stored by hash, and the stored study names the hash only.
    const std::string stl_mm = hopper_stl_text(dir, 1000.0);
    res = client.Post("/api/studies", study_with_hopper({{"stl_base64", base64(stl_mm)}, {"unit", "mm"}}).dump(),
                      "application/json");
    ASSERT_EQ(res->status, 201) << res->body;
    server::Store store(db);
    server::Statement s = store.prepare("SELECT source_text FROM studies");
    ASSERT_TRUE(s.step());
    const json stored = json::parse(s.text(0));
    EXPECT_EQ(stored["geometry"]["hopper_stl"], json({{"sha256", server::sha256_hex(stl_mm)}, {"unit", "mm"}}));
    EXPECT_EQ(server::MeshCatalog(store).content(server::sha256_hex(stl_mm)).value_or(""), stl_mm);
    server::Statement j = store.prepare("SELECT case_json FROM jobs LIMIT 1");
    ASSERT_TRUE(j.step());
    EXPECT_EQ(json::parse(j.text(0))["geometry"]["hopper_stl"]["sha256"], server::sha256_hex(stl_mm));
}

// A worker checks what it fetched against the hash: altered content or a missing mesh fails the
// job for good (not retried), and the error names the hash, never the content.
TEST(Meshes, ATamperedOrMissingMeshFailsTheJobDeterministicallyQuotingNothing) {
    TempDir dir;
    const std::string db = dir.file("m.db");
    const std::string stl = hopper_stl_text(dir);
    const std::string sha = server::sha256_hex(stl);
    {
        server::Store store(db);
        server::MeshCatalog(store).upload(stl, {});
        server::StudyCatalog(store).submit({study_with_hopper({{"sha256", sha}}).dump(), "s.json", std::nullopt}, {});
        store.exec("UPDATE meshes SET content = CAST('solid x' || char(10) || 'root:secret-hash:19000' AS BLOB)");
        store.exec("DELETE FROM jobs WHERE id > 2");   // two jobs: one tampered, one missing
    }
    server::QueueConfig queue;
    queue.retry_backoff_s = 0;
    server::LocalJobSource source(db, queue);
    std::atomic<bool> stop{false};
    server::WorkerOptions o;
    o.exit_when_drained = true;
    o.max_jobs = 1;
    o.log = [](const std::string&) {};
    server::Worker(source, FakeRunner(), {"w1", "h", "v1"}, o, stop).run();
    { server::Store store(db); store.exec("DELETE FROM meshes"); }
    server::Worker(source, FakeRunner(), {"w1", "h", "v1"}, o, stop).run();

    server::Store store(db);
    server::Statement s = store.prepare("SELECT state, error_kind, last_error, failures FROM jobs ORDER BY id");
    for (const char* expected : {"does not match its SHA-256", "is not in"}) {
        ASSERT_TRUE(s.step());
        EXPECT_EQ(s.text(0), "failed");
        EXPECT_EQ(s.text(1), "deterministic");
        EXPECT_EQ(s.integer(3), 1);   // one attempt: not retried
        const std::string error = s.text(2);
        EXPECT_NE(error.find(expected), std::string::npos) << error;
        EXPECT_NE(error.find(sha), std::string::npos) << error;
        EXPECT_NE(error.find("geometry.hopper_stl"), std::string::npos) << error;
        EXPECT_EQ(error.find("secret"), std::string::npos) << error;
        EXPECT_EQ(error.find("root"), std::string::npos) << error;
    }
}

// A job whose payload names a host path (the payload of jobs stored by older servers) is never
// run: the worker refuses the case before anything could open the path, for good, quoting nothing.
TEST(Meshes, AJobPayloadNamingAHostPathFailsWithoutOpeningIt) {
    TempDir dir;
    const std::string db = dir.file("m.db"), fifo = dir.file("fifo.stl");
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);   // opening it would block the worker for ever
    {
        json study = study_with_hopper(nullptr);
        study.erase("matrix");
        server::Store store(db);
        server::StudyCatalog(store).submit({study.dump(), "s.json", std::nullopt}, {});
        server::Statement s = store.prepare("SELECT case_json FROM jobs WHERE id = 1");
        ASSERT_TRUE(s.step());
        json payload = json::parse(s.text(0));
        payload["geometry"]["hopper_stl"] = fifo;
        store.prepare("UPDATE jobs SET case_json = ? WHERE id = 1").bind(payload.dump()).run();
    }
    server::LocalJobSource source(db, {});
    std::atomic<bool> stop{false};
    server::WorkerOptions o;
    o.exit_when_drained = true;
    o.log = [](const std::string&) {};
    const server::CaseRunner engine = [](const silo::SiloCase& c, const silo::RunHooks& h) {
        return silo::run_silo_case(c, h);
    };
    std::atomic<bool> finished{false};
    std::thread worker([&] {
        server::Worker(source, engine, {"w1", "h", "v1"}, o, stop).run();
        finished = true;
    });
    const bool returned = wait_until([&] { return finished.load(); }, 60);
    if (!returned) {   // unblock the FIFO so the thread can be joined, then fail
        std::ofstream(fifo) << "solid x\n";
        stop = true;
    }
    worker.join();
    ASSERT_TRUE(returned) << "the worker opened the FIFO";
    server::Store store(db);
    server::Statement s = store.prepare("SELECT state, error_kind, last_error FROM jobs WHERE id = 1");
    ASSERT_TRUE(s.step());
    EXPECT_EQ(s.text(0), "failed");
    EXPECT_EQ(s.text(1), "deterministic");
    EXPECT_NE(s.text(2).find("/geometry/hopper_stl"), std::string::npos) << s.text(2);
}

// The client side: a study file names its meshes by paths relative to its own folder (here in
// mm); they are read, checked and replaced by references. Devices and FIFOs are never opened.
TEST(Meshes, TheClientResolvesARelativeMeshPathInMillimetres) {
    TempDir dir;
    fs::create_directories(dir.path() / "study" / "parts");
    const std::string stl_mm = hopper_stl_text(dir, 1000.0);
    write_text(dir.file("study/parts/hopper.stl"), stl_mm);
    const json file = study_with_hopper({{"path", "parts/hopper.stl"}, {"unit", "mm"}});

    const server::LocalStudy local = server::resolve_mesh_files(file.dump(), dir.path() / "study");
    ASSERT_EQ(local.meshes.size(), 1u);
    EXPECT_EQ(local.meshes[0].bytes, stl_mm);
    const json sent = json::parse(local.text);
    EXPECT_EQ(sent["geometry"]["hopper_stl"], json({{"sha256", server::sha256_hex(stl_mm)}, {"unit", "mm"}}));

    silo::Study study = silo::parse_study_text(local.text);
    server::attach_meshes(study, local.meshes);
    const auto in_file = dem::parse_stl(stl_mm, "file");
    const auto& attached = *study.cases[0].geometry.hopper_stl->triangles;
    ASSERT_EQ(attached.size(), in_file.size());
    EXPECT_EQ(attached[3].v[1], 1e-3 * in_file[3].v[1]);
    double rim = 0;
    for (const dem::Triangle& t : attached)
        for (const dem::Vec3& p : t.v) rim = std::max(rim, std::hypot(p.x(), p.y()));
    EXPECT_NEAR(rim, 0.075, 1e-12);   // the thesis hopper's rim, in metres

    const std::string fifo = dir.file("study/fifo.stl");
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    for (const std::string& path : {std::string("fifo.stl"), std::string("/dev/zero"), std::string("missing.stl")}) {
        try {
            server::resolve_mesh_files(study_with_hopper(path).dump(), dir.path() / "study");
            ADD_FAILURE() << "accepted " << path;
        } catch (const server::ServiceError& e) {
            EXPECT_EQ(e.field, "/geometry/hopper_stl") << path;
        }
    }

    // granary submit: uploads the file, submits the study by hash.
    const std::string db = dir.file("m.db");
    InProcessServer server(db);
    write_text(dir.file("study/s.json"), file.dump());
    auto out = run_command({client_binary(), "submit", dir.file("study/s.json"), "--server", server.url(), "--token",
                            InProcessServer::kToken},
                           dir.file("submit.log"), 60);
    ASSERT_EQ(out.code, 0) << out.output;
    server::Store store(db);
    EXPECT_EQ(server::MeshCatalog(store).content(server::sha256_hex(stl_mm)).value_or(""), stl_mm);
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM jobs"), 4);
}

// One tiny silo with a mesh hopper, run by a worker that gets the mesh from the server by hash,
// and run straight from the same STL file read by path: the same result, bit for bit.
TEST(Meshes, AMeshByHashRunsBitIdenticalToTheSameMeshReadFromItsFile) {
    if (std::getenv("GRANARY_SKIP_ENGINE_TESTS")) GTEST_SKIP() << "GRANARY_SKIP_ENGINE_TESTS is set";
    TempDir dir;
    const std::string stl = hopper_stl_text(dir);
    const std::string stl_path = dir.file("hopper.stl");
    write_text(stl_path, stl);
    json study = {{"format_version", 1},
                  {"name", "tiny-mesh"},
                  {"particles", {{"fill_mass_kg", 2.28}}},
                  {"run", {{"scale", 0.01}, {"max_fill_time_s", 0.2}, {"max_settle_time_s", 0.1},
                           {"max_discharge_time_s", 0.4}, {"jam_time_s", 0.2}, {"seed", 3}, {"threads", 2}}}};

    const std::string db = dir.file("m.db");
    InProcessServer server(db);
    auto up = server.writer().Post("/api/meshes", stl, "model/stl");
    ASSERT_TRUE(up);
    ASSERT_EQ(up->status, 201) << up->body;
    json by_hash = study;
    by_hash["geometry"]["hopper_stl"] = {{"sha256", server::sha256_hex(stl)}};
    ASSERT_EQ(server.writer().Post("/api/studies", by_hash.dump(), "application/json")->status, 201);

    server::HttpJobSource source(server.url(), InProcessServer::kToken);
    std::atomic<bool> stop{false};
    server::WorkerOptions o;
    o.exit_when_drained = true;
    o.log = [](const std::string&) {};
    const server::CaseRunner engine = [](const silo::SiloCase& c, const silo::RunHooks& h) {
        return silo::run_silo_case(c, h);
    };
    const server::WorkerStats stats = server::Worker(source, engine, {"w1", "h", "v1"}, o, stop).run();
    ASSERT_EQ(stats.completed, 1) << db_count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'failed'");

    // The reference: the same case with its hopper read from its file by path.
    silo::SiloCase by_path = silo::parse_study(study).cases[0];
    by_path.geometry.hopper_stl = silo::MeshRef{server::sha256_hex(stl), silo::MeshUnit::m,
                                                std::make_shared<std::vector<dem::Triangle>>(dem::read_stl(stl_path))};
    json direct = silo::result_to_json(silo::run_silo_case(by_path));
    server::Store store(db);
    json stored = silo::result_to_json(*server::ResultStore(store).load(1));
    direct.erase("wall_seconds");
    stored.erase("wall_seconds");
    EXPECT_GT(stored["particle_count"].get<int>(), 100);
    EXPECT_EQ(stored, direct);
    // granary run: reads the study's mesh file (relative to the study), stores it, runs it by hash.
    json by_file = study;
    by_file["geometry"]["hopper_stl"] = "walls/hopper.stl";
    fs::create_directories(dir.path() / "walls");
    write_text(dir.file("walls/hopper.stl"), stl);
    write_text(dir.file("tiny-mesh.json"), by_file.dump());
    auto run = run_command({client_binary(), "run", dir.file("tiny-mesh.json"), "--db", dir.file("run.db"), "--out",
                            dir.file("out")},
                           dir.file("run.log"), 600);
    ASSERT_EQ(run.code, 0) << run.output;
    server::Store run_store(dir.file("run.db"));
    json by_run = silo::result_to_json(*server::ResultStore(run_store).load(1));
    by_run.erase("wall_seconds");
    EXPECT_EQ(by_run, direct);

    // The mesh shaped the run: the analytic cone gives another result.
    silo::SiloCase analytic = by_path;
    analytic.geometry.hopper_stl.reset();
    json cone = silo::result_to_json(silo::run_silo_case(analytic));
    cone.erase("wall_seconds");
    EXPECT_NE(cone, direct);
}

}  // namespace
}  // namespace granary::testing
