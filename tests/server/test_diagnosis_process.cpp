// Diagnoses with real processes: granary-server (its orchestrator thread) and granary-worker-fake
// processes; the server stopped or killed mid-diagnosis resumes it without running a case twice;
// the granary CLI's measured upload, diagnose --wait and diagnosis.
#include <gtest/gtest.h>

#include "support/diagnosis_support.hpp"
#include "support/study_db.hpp"
#include "support/test_env.hpp"

namespace granary::testing {
namespace {

using nlohmann::json;

// A served database with the small study (its own jobs cancelled, so the worker only runs the
// diagnosis's), measured data, and a fake worker process.
class ServedDiagnosis {
public:
    explicit ServedDiagnosis(const TempDir& dir, int steps = 10, double step_s = 0.03)
        : dir_(dir), db_(dir.file("served.db")), server_(dir, db_, {"--lease", "3"}) {
        auto writer = this->writer();
        EXPECT_EQ(writer.Post("/api/studies", small_study(), "application/json")->status, 201);
        EXPECT_EQ(writer.Post("/api/studies/1/cancel", "", "application/json")->status, 200);
        EXPECT_EQ(writer.Post("/api/studies/1/measured", small_measured_csv(), "text/csv")->status, 201);
        worker_ = std::make_unique<Child>(
            std::vector<std::string>{fake_worker_binary(), "--server", server_.url(), "--poll", "0.05",
                                     "--checkpoint-dir", dir.file("ckpt")},
            dir.file("worker.log"),
            std::map<std::string, std::string>{{"GRANARY_FAKE_STEPS", std::to_string(steps)},
                                               {"GRANARY_FAKE_STEP_S", std::to_string(step_s)},
                                               {"GRANARY_TOKEN", ServerProcess::kToken}});
    }
    ~ServedDiagnosis() {
        worker_->signal(SIGTERM);
        worker_->wait(15);
    }
    httplib::Client writer() const { return loopback_client(server_.port(), ServerProcess::kToken); }
    json diagnosis(int id) const {
        auto res = loopback_client(server_.port()).Get(("/api/diagnoses/" + std::to_string(id)).c_str());
        return res && res->status == 200 ? json::parse(res->body) : json();
    }
    ServerProcess& server() { return server_; }
    Child& worker() { return *worker_; }
    const std::string& db() const { return db_; }

private:
    const TempDir& dir_;
    std::string db_;
    ServerProcess server_;
    std::unique_ptr<Child> worker_;
};

class DiagnosisRestart : public ::testing::TestWithParam<int> {};

TEST_P(DiagnosisRestart, AServerStoppedMidDiagnosisResumesItAndRunsNoCaseTwice) {
    TempDir dir;
    ServedDiagnosis served(dir);
    auto res = served.writer().Post("/api/studies/1/diagnose", quick_diagnosis_options().dump(), "application/json");
    ASSERT_EQ(res->status, 202) << res->body;
    ASSERT_TRUE(wait_until(
        [&] {
            json d = served.diagnosis(1);
            return d.is_object() && d["progress"]["runs_done"].get<int>() >= 3;
        },
        30))
        << served.worker().log();
    json before = served.diagnosis(1);
    ASSERT_EQ(before["status"], "running") << before.dump(2);

    if (GetParam() == SIGKILL) {   // a crash: the lease (3 s) has to expire first
        served.server().process().signal(SIGKILL);
        served.server().process().wait(10);
        served.server().start(served.server().port());
    } else {                       // a stop: the lease is given back at once
        served.server().restart();
    }
    ASSERT_TRUE(wait_until([&] { return served.diagnosis(1)["status"] == "done"; }, 60))
        << served.diagnosis(1).dump(2) << served.worker().log() << read_text(dir.file("server.log"));
    json d = served.diagnosis(1);
    EXPECT_GE(d["resumes"].get<int>(), 1);
    EXPECT_TRUE(d["verdict"].is_string());
    const long long runs = d["report"]["runs"].get<long long>();
    // diagnose() ran again from the start after the restart: its re-submitted runs found their
    // jobs (by key) instead of running again.
    EXPECT_EQ(db_count(served.db(), "SELECT COUNT(*) FROM jobs WHERE diagnosis_id = 1"), runs);
    EXPECT_EQ(db_count(served.db(), "SELECT COUNT(*) FROM jobs WHERE diagnosis_id = 1 AND state = 'done'"), runs);
    EXPECT_EQ(db_count(served.db(), "SELECT COUNT(*) FROM attempts a JOIN jobs j ON j.id = a.job_id"
                                    " WHERE j.diagnosis_id = 1 AND a.state = 'succeeded'"),
              runs);
    EXPECT_EQ(db_count(served.db(), "SELECT COUNT(*) FROM diagnoses"), 1);
}

INSTANTIATE_TEST_SUITE_P(StopAndCrash, DiagnosisRestart, ::testing::Values(SIGTERM, SIGKILL),
                         [](const ::testing::TestParamInfo<int>& p) { return p.param == SIGKILL ? "Killed" : "Stopped"; });

TEST(DiagnosisCli, UploadDiagnoseWaitAndShowTheReport) {
    TempDir dir;
    ServedDiagnosis served(dir, 3, 0.005);
    write_text(dir.file("lab.csv"), small_measured_csv());
    write_text(dir.file("bad.csv"), "mixture,dr,fines_fraction,quantity,x,y\nA,2.16,0.1,fines_ratio,0.2,-1\n");
    json options = quick_diagnosis_options();
    options.erase("candidates");
    write_text(dir.file("quick.json"), options.dump());
    std::map<std::string, std::string> env{{"GRANARY_SERVER", served.server().url()},
                                           {"GRANARY_TOKEN", ServerProcess::kToken}};
    auto run = [&](std::vector<std::string> args) {
        args.insert(args.begin(), client_binary());
        return run_command(args, dir.file("cli-" + server::random_hex(4) + ".log"), 60, env);
    };

    auto bad = run({"measured", "upload", "1", dir.file("bad.csv")});
    EXPECT_EQ(bad.code, 3) << bad.output;
    EXPECT_NE(bad.output.find("line 2, column y"), std::string::npos) << bad.output;
    auto good = run({"measured", "upload", "1", dir.file("lab.csv")});
    EXPECT_EQ(good.code, 0) << good.output;
    EXPECT_NE(good.output.find("version 2 of 2"), std::string::npos) << good.output;
    auto unknown = run({"diagnose", "1", "--candidates", "telepathy"});
    EXPECT_EQ(unknown.code, 3) << unknown.output;
    EXPECT_NE(unknown.output.find("/candidates/0"), std::string::npos) << unknown.output;

    auto diagnosed = run({"diagnose", "1", "--candidates", "pair_rolling", "--options", dir.file("quick.json"), "--wait"});
    EXPECT_EQ(diagnosed.code, 0) << diagnosed.output;
    EXPECT_NE(diagnosed.output.find("diagnosis 1: running"), std::string::npos) << diagnosed.output;
    EXPECT_NE(diagnosed.output.find("DIAGNOSIS"), std::string::npos) << diagnosed.output;
    auto shown = run({"diagnosis", "1", "--json"});
    EXPECT_EQ(shown.code, 0) << shown.output;
    EXPECT_EQ(json::parse(shown.output)["status"], "done");
    auto listed = run({"diagnoses", "1"});
    EXPECT_EQ(listed.code, 0) << listed.output;
    EXPECT_NE(listed.output.find("done"), std::string::npos) << listed.output;
    EXPECT_EQ(run({"diagnosis", "99"}).code, 4);
}

}  // namespace
}  // namespace granary::testing
