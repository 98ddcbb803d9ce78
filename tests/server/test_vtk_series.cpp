// A job's VTK series kept with its result: the ustar writer, a real engine run whose worker packs
// the series and hands it to a database (--db) or a server (--server), GET /api/jobs/{id}/vtk.tar,
// and a series over max_vtk_bytes (the job completes, only its size is kept).
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>

#include "common/digest.hpp"
#include "jobs/http_job_source.hpp"
#include "jobs/local_job_source.hpp"
#include "silo/study.hpp"
#include "catalog/study_catalog.hpp"
#include "support/in_process_server.hpp"
#include "support/test_env.hpp"
#include "jobs/ustar.hpp"
#include "jobs/worker.hpp"

namespace granary::server {
namespace {

using nlohmann::json;
using testing::TempDir;
namespace fs = std::filesystem;

std::string octal_field(const std::string& tar, std::size_t at, std::size_t width) {
    return std::string(tar.data() + at, tar.data() + at + width);
}

unsigned header_sum(const std::string& tar, std::size_t at) {
    unsigned sum = 0;
    for (std::size_t i = 0; i < 512; ++i) sum += (i >= 148 && i < 156) ? ' ' : static_cast<unsigned char>(tar[at + i]);
    return sum;
}

TEST(Ustar, HeadersChecksumsAndPaddingAreThoseOfTheFormat) {
    UstarWriter w;
    w.add_directory("A_r0", 1700000000);
    w.add_file("A_r0/run.pvd", "hello", 1700000000);
    w.add_file("A_r0/empty.vtp", "", 1700000000);
    const std::string tar = w.finish();
    // Three headers, one 512-byte block of content for "hello", two zero blocks.
    ASSERT_EQ(tar.size(), 512u * 6);
    EXPECT_EQ(std::string(tar.data(), 5), "A_r0/");
    EXPECT_EQ(tar[156], '5');
    EXPECT_EQ(std::string(tar.data() + 257, 6), std::string("ustar\0", 6));
    EXPECT_EQ(std::string(tar.data() + 263, 2), "00");
    const std::size_t file = 512;
    EXPECT_EQ(std::string(tar.data() + file), "A_r0/run.pvd");
    EXPECT_EQ(tar[file + 156], '0');
    EXPECT_EQ(octal_field(tar, file + 124, 12), std::string("00000000005\0", 12));
    EXPECT_EQ(octal_field(tar, file + 100, 8), std::string("0000644\0", 8));
    for (std::size_t at : {std::size_t{0}, file, std::size_t{3 * 512}}) {
        unsigned stored = std::stoul(octal_field(tar, at + 148, 6), nullptr, 8);
        EXPECT_EQ(stored, header_sum(tar, at)) << "header at " << at;
        EXPECT_EQ(tar[at + 154], '\0');
        EXPECT_EQ(tar[at + 155], ' ');
    }
    EXPECT_EQ(std::string(tar.data() + 2 * 512, 5), "hello");
    EXPECT_EQ(tar.substr(2 * 512 + 5, 512 - 5), std::string(512 - 5, '\0'));   // padded to the block
    EXPECT_EQ(tar.substr(4 * 512), std::string(1024, '\0'));                  // end of archive
}

TEST(Ustar, LongNamesSplitIntoPrefixAndBadNamesAreRefused) {
    UstarWriter w;
    const std::string folder(120, 'd'), name = folder + "/particles_00001.vtp";
    w.add_file(name, "x", 0);
    std::string tar = w.finish();
    EXPECT_EQ(std::string(tar.data()), "particles_00001.vtp");
    EXPECT_EQ(std::string(tar.data() + 345), folder);
    EXPECT_THROW(w.add_file(std::string(101, 'n'), "x", 0), std::invalid_argument);   // no '/' to split at
    EXPECT_THROW(w.add_file("/etc/passwd", "x", 0), std::invalid_argument);
    EXPECT_THROW(w.add_file("a/../b", "x", 0), std::invalid_argument);
}

TEST(Ustar, TarListsAndExtractsADirectoryArchive) {
    TempDir dir;
    fs::create_directories(dir.path() / "src" / "sub");
    testing::write_text(dir.file("src/run.pvd"), "<VTKFile/>");
    testing::write_text(dir.file("src/sub/b.txt"), std::string(700, 'b'));   // more than one block
    std::ofstream(dir.file("out.tar"), std::ios::binary) << ustar_of_directory(dir.path() / "src", "C_r1");
    auto listed = testing::run_command({"/usr/bin/tar", "-tf", dir.file("out.tar")}, dir.file("tar.log"), 20);
    ASSERT_EQ(listed.code, 0) << listed.output;
    EXPECT_EQ(listed.output, "C_r1/\nC_r1/sub/\nC_r1/run.pvd\nC_r1/sub/b.txt\n");
    fs::create_directories(dir.path() / "x");
    auto extracted = testing::run_command({"/usr/bin/tar", "-xf", dir.file("out.tar"), "-C", dir.file("x")},
                                          dir.file("tar-x.log"), 20);
    ASSERT_EQ(extracted.code, 0) << extracted.output;
    EXPECT_EQ(testing::read_text(dir.file("x/C_r1/sub/b.txt")), std::string(700, 'b'));
    EXPECT_EQ(testing::read_text(dir.file("x/C_r1/run.pvd")), "<VTKFile/>");
}

// One coarse species at 2 % of the thesis fill, a short discharge, a snapshot every 0.25 s.
json vtk_study() {
    return json::parse(R"({
      "format_version": 1, "name": "vtk",
      "particles": {"fill_mass_kg": 2.28},
      "run": {"scale": 0.02, "scale_geometry": false, "max_fill_time_s": 0.3, "max_settle_time_s": 0.2,
              "max_discharge_time_s": 0.5, "jam_time_s": 0.3, "seed": 7, "replicates": 1, "threads": 2,
              "vtk_interval_s": 0.25}
    })");
}

class VtkSeries : public ::testing::Test {
protected:
    void SetUp() override {
        if (std::getenv("GRANARY_SKIP_ENGINE_TESTS")) GTEST_SKIP() << "GRANARY_SKIP_ENGINE_TESTS is set";
        Store store(db_);
        StudyCatalog(store).submit({vtk_study().dump(), "vtk.json", std::nullopt}, SubmitPolicy{});
    }
    WorkerStats run_worker(JobSource& source) {
        WorkerOptions o;
        o.checkpoint_dir = dir_.file("ckpt");
        o.exit_when_drained = true;
        o.idle_poll_s = 0.05;
        o.log = [this](const std::string& line) { log_ += line + "\n"; };
        std::atomic<bool> stop{false};
        const CaseRunner engine = [](const silo::SiloCase& c, const silo::RunHooks& h) { return silo::run_silo_case(c, h); };
        return Worker(source, engine, {"w1", "h", "v1"}, o, stop).run();
    }
    // Extracts the archive and checks it is the case's whole series: run.pvd names walls.vtp and
    // every particle file, each of which is in the archive.
    void expect_whole_series(const std::string& tar, int snapshots) {
        std::ofstream(dir_.file("job.tar"), std::ios::binary) << tar;
        fs::create_directories(dir_.path() / "x");
        auto x = testing::run_command({"/usr/bin/tar", "-xf", dir_.file("job.tar"), "-C", dir_.file("x")},
                                      dir_.file("tar.log"), 20);
        ASSERT_EQ(x.code, 0) << x.output;
        const fs::path series = dir_.path() / "x" / "mono_r0";
        ASSERT_TRUE(fs::exists(series / "run.pvd"));
        ASSERT_TRUE(fs::exists(series / "walls.vtp"));
        std::set<std::string> particle_files;
        for (const auto& e : fs::directory_iterator(series))
            if (e.path().filename().string().rfind("particles_", 0) == 0) particle_files.insert(e.path().filename().string());
        EXPECT_EQ(static_cast<int>(particle_files.size()), snapshots);
        EXPECT_GE(snapshots, 2);
        const std::string pvd = testing::read_text((series / "run.pvd").string());
        std::set<std::string> named;
        std::regex file_attr(R"re(file="(particles_[0-9]+\.vtp)")re");
        for (std::sregex_iterator it(pvd.begin(), pvd.end(), file_attr), end; it != end; ++it) named.insert((*it)[1]);
        EXPECT_EQ(named, particle_files);
        EXPECT_NE(pvd.find("walls.vtp"), std::string::npos);
    }

    TempDir dir_;
    std::string db_ = dir_.file("v.db");
    std::string log_;
};

TEST_F(VtkSeries, ADbWorkerStoresTheCaseSeriesAsOneArchiveAndRemovesItsFolder) {
    LocalJobSource source(db_, {});
    auto stats = run_worker(source);
    ASSERT_EQ(stats.completed, 1) << log_;
    Store store(db_);
    Statement s = store.prepare("SELECT bytes, sha256, size_bytes, snapshots FROM job_vtk WHERE job_id = 1");
    ASSERT_TRUE(s.step()) << log_;
    const std::string tar = s.blob(0);
    EXPECT_EQ(sha256_hex(tar), s.text(1));
    EXPECT_EQ(static_cast<std::int64_t>(tar.size()), s.integer(2));
    expect_whole_series(tar, static_cast<int>(s.integer(3)));
    EXPECT_TRUE(fs::is_empty(dir_.file("ckpt"))) << "the series folder and checkpoint are removed once handed over";
}

TEST_F(VtkSeries, AServerWorkerUploadsItAndTheJobServesItAsATarFile) {
    testing::InProcessServer server(db_);
    HttpJobSource source(server.url(), testing::InProcessServer::kToken, 20);
    ASSERT_EQ(run_worker(source).completed, 1) << log_;
    auto reader = server.reader();
    json job = testing::body_json(reader.Get("/api/jobs/1"));
    ASSERT_TRUE(job["vtk"].is_object()) << job.dump();
    EXPECT_TRUE(job["vtk_refused"].is_null());
    auto res = reader.Get("/api/jobs/1/vtk.tar");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    EXPECT_EQ(res->get_header_value("Content-Type"), "application/x-tar");
    EXPECT_EQ(res->get_header_value("Content-Disposition"), "attachment; filename=\"mono_r0-vtk.tar\"");
    EXPECT_EQ(job["vtk"]["size_bytes"].get<std::size_t>(), res->body.size());
    expect_whole_series(res->body, job["vtk"]["snapshots"].get<int>());
}

TEST_F(VtkSeries, ASeriesOverMaxVtkBytesIsNotKeptButTheJobCompletesAndSaysWhy) {
    ApiConfig config = testing::InProcessServer::default_config();
    config.max_vtk_bytes = 4096;
    testing::InProcessServer server(db_, config);
    HttpJobSource source(server.url(), testing::InProcessServer::kToken, 20);
    ASSERT_EQ(run_worker(source).completed, 1) << log_;
    auto reader = server.reader();
    json job = testing::body_json(reader.Get("/api/jobs/1"));
    EXPECT_EQ(job["state"], "done");
    EXPECT_TRUE(job["vtk"].is_null());
    ASSERT_TRUE(job["vtk_refused"].is_object()) << job.dump();
    EXPECT_GT(job["vtk_refused"]["size_bytes"].get<std::int64_t>(), 4096);
    EXPECT_NE(job["vtk_refused"]["reason"].get<std::string>().find("max_vtk_bytes"), std::string::npos);
    auto res = reader.Get("/api/jobs/1/vtk.tar");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 404);
    EXPECT_EQ(testing::body_json(res)["error"]["field"], "vtk");
    EXPECT_NE(log_.find("VTK series not kept"), std::string::npos) << log_;
    EXPECT_TRUE(fs::is_empty(dir_.file("ckpt")));
}

TEST_F(VtkSeries, AnUploadWithTheWrongHashOrNoLeaseChangesNothing) {
    testing::InProcessServer server(db_);
    Store store(db_);
    auto claim = JobQueue(store, {}).claim({"w", "h", "v"});
    ASSERT_TRUE(claim);
    auto writer = server.writer();
    const std::string body = "not the archive";
    httplib::Headers headers{{"X-Granary-Lease-Token", claim->lease_token},
                             {"X-Granary-Sha256", std::string(64, 'a')},
                             {"X-Granary-Size-Bytes", std::to_string(body.size())},
                             {"X-Granary-Snapshots", "1"}};
    auto bad_hash = writer.Post("/api/worker/vtk", headers, body, "application/x-tar");
    ASSERT_TRUE(bad_hash);
    EXPECT_EQ(bad_hash->status, 400);
    EXPECT_EQ(testing::body_json(bad_hash)["error"]["field"], "sha256");
    headers.erase("X-Granary-Sha256");
    headers.emplace("X-Granary-Sha256", sha256_hex(body));
    headers.erase("X-Granary-Lease-Token");
    headers.emplace("X-Granary-Lease-Token", "not-a-lease");
    auto no_lease = writer.Post("/api/worker/vtk", headers, body, "application/x-tar");
    ASSERT_TRUE(no_lease);
    EXPECT_EQ(no_lease->status, 409);
    headers.erase("X-Granary-Snapshots");
    auto missing = writer.Post("/api/worker/vtk", headers, body, "application/x-tar");
    ASSERT_TRUE(missing);
    EXPECT_EQ(missing->status, 400);
    EXPECT_EQ(testing::body_json(missing)["error"]["field"], "X-Granary-Snapshots");
    Statement n = store.prepare("SELECT COUNT(*) FROM job_vtk");
    n.step();
    EXPECT_EQ(n.integer(0), 0);
}

}  // namespace
}  // namespace granary::server
