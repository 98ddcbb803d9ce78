// Measured data upload and diagnoses over the HTTP API (server in a thread of this process),
// with the orchestrator and a fake worker in threads too: the diagnosis's runs go through the
// job queue end to end.
#include <gtest/gtest.h>

#include <thread>

#include "analysis/measured_data.hpp"
#include "api/diagnosis_service.hpp"
#include "jobs/local_job_source.hpp"
#include "support/diagnosis_support.hpp"
#include "support/fake_runner.hpp"
#include "support/in_process_server.hpp"
#include "store/run_cache.hpp"
#include "support/study_db.hpp"
#include "jobs/worker.hpp"

namespace granary::server {
namespace {

using nlohmann::json;
using testing::body_json;
using testing::InProcessServer;
using testing::TempDir;

// A thread that runs until the fixture ends.
class Background {
public:
    template <class Fn>
    explicit Background(Fn fn) : thread_([this, fn] { fn(stop_); }) {}
    ~Background() {
        stop_ = true;
        thread_.join();
    }

private:
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

class DiagnosisApiTest : public ::testing::Test {
protected:
    DiagnosisApiTest() : db_(dir_.file("diag.db")), server_(db_) {
        auto res = server_.writer().Post("/api/studies?file=small.json", testing::small_study(), "application/json");
        EXPECT_EQ(res->status, 201);   // study 1: 4 cases x 2 replicates
    }

    httplib::Result upload(const std::string& body, const std::string& type = "text/csv", int study = 1) {
        return server_.writer().Post(("/api/studies/" + std::to_string(study) + "/measured").c_str(), body, type.c_str());
    }
    httplib::Result diagnose(const json& options) {
        return server_.writer().Post("/api/studies/1/diagnose", options.dump(), "application/json");
    }
    json diagnosis(int id) { return body_json(server_.reader().Get(("/api/diagnoses/" + std::to_string(id)).c_str())); }
    bool wait_for_status(int id, const std::string& status, double timeout_s) {
        return testing::wait_until([&] { return diagnosis(id)["status"] == status; }, timeout_s, 0.05);
    }
    long long count(const std::string& sql) { return testing::db_count(db_, sql); }

    // Queues a diagnosis of `study` with the quick options and drives it to its end here, as an
    // orchestrator of engine build `engine_build` (workers: start_worker). Its final state.
    json diagnose_with_build(int study, const std::string& engine_build) {
        auto res = server_.writer().Post(("/api/studies/" + std::to_string(study) + "/diagnose").c_str(),
                                         testing::quick_diagnosis_options().dump(), "application/json");
        EXPECT_EQ(res->status, 202) << res->body;
        const int id = body_json(res)["id"].get<int>();
        OrchestratorOptions o{InProcessServer::default_config().queue, 0.02, [](const std::string&) {}};
        o.engine_build = engine_build;
        std::atomic<bool> stop{false};
        EXPECT_TRUE(DiagnosisOrchestrator(db_, o).run_one(stop, id));
        json d = diagnosis(id);
        EXPECT_EQ(d["status"], "done") << d.dump(2);
        return d;
    }
    long long jobs_of(const json& d) { return count("SELECT COUNT(*) FROM jobs WHERE diagnosis_id = " + d["id"].dump()); }

    void start_orchestrator() {
        orchestrator_ = std::make_unique<Background>([this](const std::atomic<bool>& stop) {
            OrchestratorOptions o{InProcessServer::default_config().queue, 0.02, [](const std::string&) {}};
            DiagnosisOrchestrator(db_, o).run(stop);
        });
    }
    // worker_engine: the engine_version the worker reports; only runs made by this build's own
    // (engine_version()) enter the run cache.
    void start_worker(const std::string& worker_engine = "v") {
        worker_ = std::make_unique<Background>([this, worker_engine](const std::atomic<bool>& stop) {
            LocalJobSource source(db_, InProcessServer::default_config().queue);
            WorkerOptions o;
            o.checkpoint_dir = dir_.file("ckpt");
            o.idle_poll_s = 0.02;
            o.heartbeat_every_s = 0.2;
            o.log = [](const std::string&) {};
            Worker(source, testing::FakeRunner({3, 0.001, ""}), {"w", "h", worker_engine}, o, stop).run();
        });
    }

    TempDir dir_;
    std::string db_;
    InProcessServer server_;
    std::unique_ptr<Background> worker_, orchestrator_;
};

struct BadUpload {
    std::string what, body, content_type, field, reason;
};

TEST_F(DiagnosisApiTest, AnUploadThatFailsValidationNamesTheFieldAndStoresNothing) {
    const std::string header = "mixture,dr,fines_fraction,quantity,x,y\n";
    const std::vector<BadUpload> bad = {
        {"unknown case", header + "A,2.16,0.1,fines_ratio,0.2,1.1\nB,2.5,0.1,fines_ratio,0.2,1.1\n", "text/csv",
         "line 3, column dr", "matches no case"},
        {"NaN", header + "A,2.16,0.1,fines_ratio,0.2,nan\n", "text/csv", "line 2, column y", ""},
        {"x not increasing", header + "A,2.16,0.1,fines_ratio,0.4,1.1\nA,2.16,0.1,fines_ratio,0.3,1.0\n", "text/csv",
         "line 3, column x", "greater than the previous x"},
        {"negative mass", header + "A,2.16,0.1,discharged_mass,0.5,-0.1\n", "text/csv", "line 2, column y",
         "must not be negative"},
        {"unknown quantity", header + "A,2.16,0.1,temperature,0,20\n", "text/csv", "line 2, column quantity",
         "unknown quantity"},
        {"bad header", "mixture,dr,fines,quantity,x,y\nA,2.16,0.1,flow_rate,0,0.1\n", "text/csv", "line 1", "header"},
        {"no rows", header, "text/csv", "rows", "no data rows"},
        {"two mixtures, one case",
         header + "A,2.16,0.1,flow_rate,0,0.1\nB,2.16,0.1,flow_rate,0,0.1\n", "text/csv", "dataset", "both match"},
        {"JSON unknown key", R"({"rows": [{"mixture": "A", "dr": 2.16, "fines_fraction": 0.1, "quantity": "flow_rate",
                                "x": 0, "y": 0.1, "colour": "red"}]})",
         "application/json", "/rows/0/colour", "unknown key"},
        {"JSON unknown case", R"({"rows": [{"mixture": "A", "dr": 2.16, "fines_fraction": 0.1, "quantity": "flow_rate",
                                "x": 0, "y": 0.1}, {"mixture": "Z", "dr": 4, "fines_fraction": 0.1,
                                "quantity": "flow_rate", "x": 0, "y": 0.1}]})",
         "application/json", "/rows/1/dr", "matches no case"},
        {"not CSV or JSON", header + "A,2.16,0.1,flow_rate,0,0.1\n", "text/plain", "Content-Type", "text/csv"},
    };
    for (const BadUpload& b : bad) {
        SCOPED_TRACE(b.what);
        auto res = upload(b.body, b.content_type);
        ASSERT_TRUE(res);
        EXPECT_EQ(res->status, 400) << res->body;
        json error = body_json(res)["error"];
        EXPECT_EQ(error["field"], b.field) << res->body;
        EXPECT_NE(error["reason"].get<std::string>().find(b.reason), std::string::npos) << res->body;
    }
    EXPECT_EQ(count("SELECT COUNT(*) FROM measured_datasets"), 0);
    EXPECT_EQ(upload(testing::small_measured_csv(), "text/csv", 7)->status, 404);
    EXPECT_EQ(server_.reader().Get("/api/studies/1/measured")->status, 404);
}

TEST_F(DiagnosisApiTest, AGoodUploadRoundTripsAndANewUploadIsANewVersion) {
    const std::string csv = testing::small_measured_csv();
    auto first = server_.writer().Post("/api/studies/1/measured?file=lab.csv", csv, "text/csv; charset=utf-8");
    ASSERT_EQ(first->status, 201) << first->body;
    json stored = body_json(first);
    EXPECT_EQ(stored["version"], 1);
    EXPECT_EQ(stored["format"], "csv");
    EXPECT_EQ(stored["source_name"], "lab.csv");
    ASSERT_EQ(stored["mixtures"].size(), 4u);
    EXPECT_EQ(stored["mixtures"][0]["case"], "dr2.16_f0.10");
    EXPECT_EQ(stored["mixtures"][0]["quantities"]["fines_ratio"], 5);
    const json expected = analysis::to_json(analysis::parse_measured_csv(csv));
    json got = body_json(server_.reader().Get("/api/studies/1/measured"));
    EXPECT_EQ(got["data"], expected);
    EXPECT_EQ(analysis::measured_from_json(got["data"]), analysis::parse_measured_csv(csv));

    // The same content as JSON, with one value changed: version 2 is current, version 1 kept.
    json doc = expected;
    doc["rows"][0]["y"] = 1.25;
    auto second = upload(doc.dump(), "application/json");
    ASSERT_EQ(second->status, 201) << second->body;
    json latest = body_json(server_.reader().Get("/api/studies/1/measured"));
    EXPECT_EQ(latest["version"], 2);
    EXPECT_EQ(latest["versions"], 2);
    EXPECT_EQ(latest["format"], "json");
    EXPECT_EQ(latest["data"]["rows"][0]["y"], 1.25);
    EXPECT_EQ(body_json(server_.reader().Get("/api/studies/1/measured?version=1"))["data"], expected);
}

TEST_F(DiagnosisApiTest, BadDiagnoseOptionsAreRefusedByName) {
    auto none = diagnose(json::object());
    EXPECT_EQ(none->status, 409);
    EXPECT_EQ(body_json(none)["error"]["field"], "measured");
    ASSERT_EQ(upload(testing::small_measured_csv())->status, 201);
    const std::vector<std::pair<json, std::string>> bad = {
        {{{"colour", "red"}}, "/colour"},
        {{{"candidates", {"pair_rolling", "telepathy"}}}, "/candidates/1"},
        {{{"candidates", "pair_rolling"}}, "/candidates"},
        {{{"held_out_cases", {"dr9_f0.10"}}}, "/held_out_cases/0"},
        {{{"baseline_replicates", 1}}, "/baseline_replicates"},
        {{{"fit_replicates", 3}, {"baseline_replicates", 2}}, "/fit_replicates"},
        {{{"refine_steps", -1}}, "/refine_steps"},
        {{{"seed", "one"}}, "/seed"},
        {{{"min_explained_fraction", 2}}, "/min_explained_fraction"},
        {{{"held_out_cases", {"dr2.16_f0.10", "dr2.16_f0.30", "dr3_f0.10", "dr3_f0.30"}}}, "/held_out_cases"},
        {{{"max_runs_per_batch", -1}}, "/max_runs_per_batch"},
        {{{"early_end", 1.5}}, "/early_end"},
        {{{"final_start", "late"}}, "/final_start"},
        {{{"early_end", 0.5}, {"final_start", 0.4}}, "/final_start"},
        {{{"robust_k", -2}}, "/robust_k"},
        {{{"discrepancy_z", 20}}, "/discrepancy_z"},
        {{{"fit_scale", 0}}, "/fit_scale"},
        {{{"confirm_replicates", 1}}, "/confirm_replicates"},
    };
    for (const auto& [options, field] : bad) {
        SCOPED_TRACE(options.dump());
        auto res = diagnose(options);
        ASSERT_TRUE(res);
        EXPECT_EQ(res->status, 400) << res->body;
        EXPECT_EQ(body_json(res)["error"]["field"], field) << res->body;
    }
    EXPECT_EQ(count("SELECT COUNT(*) FROM diagnoses"), 0);
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE diagnosis_id IS NOT NULL"), 0);
}

TEST_F(DiagnosisApiTest, TheOptionsOfAReportAreARequestItAccepts) {
    ASSERT_EQ(upload(testing::small_measured_csv())->status, 201);
    // What the engine writes into a report (options_to_json) is a request the service accepts.
    diagnosis::DiagnosisOptions o;
    o.candidates = {"pair_rolling"};
    o.held_out_cases = {"dr3_f0.10"};
    o.max_runs_per_batch = 4;
    o.compare.early_end = 0.25;
    o.compare.final_start = 0.75;
    o.compare.robust_k = 2.0;
    auto res = diagnose(diagnosis::options_to_json(o));
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 202) << res->body;
    EXPECT_EQ(body_json(res)["options"], diagnosis::options_to_json(o));
}

TEST_F(DiagnosisApiTest, ADiagnosisRunsItsCasesThroughTheQueueAndStoresItsReport) {
    ASSERT_EQ(upload(testing::small_measured_csv())->status, 201);
    auto res = server_.writer().Post("/api/studies/1/diagnose", {{"Idempotency-Key", "d-1"}},
                                     testing::quick_diagnosis_options().dump(), "application/json");
    ASSERT_EQ(res->status, 202) << res->body;
    json queued = body_json(res);
    EXPECT_EQ(queued["id"], 1);
    EXPECT_EQ(queued["status"], "queued");
    EXPECT_TRUE(queued["report"].is_null());
    auto again = server_.writer().Post("/api/studies/1/diagnose", {{"Idempotency-Key", "d-1"}},
                                       testing::quick_diagnosis_options().dump(), "application/json");
    EXPECT_EQ(again->status, 200);   // the same request again: the same diagnosis
    EXPECT_EQ(server_.reader().Get("/api/diagnoses/1/report.txt")->status, 409);

    start_orchestrator();
    start_worker();
    ASSERT_TRUE(wait_for_status(1, "done", 60)) << diagnosis(1).dump(2);
    json d = diagnosis(1);
    EXPECT_EQ(d["progress"]["stage"], "done");
    EXPECT_EQ(d["progress"]["fraction"], 1.0);
    // Every run was a job of the queue, run once, with its result stored (8 baseline runs, then,
    // unless the baseline agrees, the candidate's probes; held-out runs only when a probe beats
    // the baseline).
    const int runs = d["report"]["runs"].get<int>();
    EXPECT_GE(runs, 8);
    EXPECT_EQ(d["progress"]["runs_done"], runs);
    EXPECT_TRUE(d["verdict"].is_string());
    EXPECT_EQ(d["report"]["verdict"], d["verdict"]);
    EXPECT_EQ(d["report"]["baseline"]["cases"].size(), 4u);
    EXPECT_EQ(d["jobs"]["done"], runs);
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE diagnosis_id = 1 AND state = 'done'"), runs);
    EXPECT_EQ(count("SELECT COUNT(*) FROM attempts a JOIN jobs j ON j.id = a.job_id WHERE j.diagnosis_id = 1"), runs);
    json run = body_json(server_.reader().Get("/api/jobs/9"));   // jobs 1-8 are the study's own
    EXPECT_EQ(run["diagnosis_id"], 1);
    EXPECT_EQ(run["state"], "done");
    // The study's own jobs and views are untouched.
    json study = body_json(server_.reader().Get("/api/studies/1"));
    EXPECT_EQ(study["jobs_total"], 8);
    EXPECT_EQ(study["counts"]["queued"], 8 - study["counts"]["done"].get<int>() - study["counts"]["running"].get<int>());
    auto text = server_.reader().Get("/api/diagnoses/1/report.txt");
    ASSERT_EQ(text->status, 200);
    EXPECT_EQ(text->body.rfind("DIAGNOSIS", 0), 0u) << text->body;
    auto metrics = server_.reader().Get("/metrics");
    EXPECT_NE(metrics->body.find("granary_diagnoses{state=\"done\"} 1"), std::string::npos) << metrics->body;
    json list = body_json(server_.reader().Get("/api/studies/1/diagnoses"));
    ASSERT_EQ(list["diagnoses"].size(), 1u);
    EXPECT_EQ(list["diagnoses"][0]["status"], "done");
    EXPECT_FALSE(list["diagnoses"][0].contains("report"));
}

TEST_F(DiagnosisApiTest, CancellingADiagnosisCancelsItsRuns) {
    ASSERT_EQ(upload(testing::small_measured_csv())->status, 201);
    ASSERT_EQ(diagnose(testing::quick_diagnosis_options())->status, 202);
    start_orchestrator();   // no worker: the baseline runs wait in the queue
    ASSERT_TRUE(testing::wait_until([&] { return count("SELECT COUNT(*) FROM jobs WHERE diagnosis_id = 1") == 8; }, 20));
    auto res = server_.writer().Post("/api/diagnoses/1/cancel", "", "application/json");
    ASSERT_EQ(res->status, 200) << res->body;
    EXPECT_EQ(body_json(res)["status"], "cancelled");
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE diagnosis_id = 1 AND state = 'cancelled'"), 8);
    ASSERT_TRUE(testing::wait_until([&] { return count("SELECT COUNT(*) FROM diagnoses WHERE owner IS NULL") == 1; }, 10));
    EXPECT_EQ(diagnosis(1)["status"], "cancelled");
    auto twice = server_.writer().Post("/api/diagnoses/1/cancel", "", "application/json");
    EXPECT_EQ(twice->status, 200);
}

TEST_F(DiagnosisApiTest, ARunningDiagnosisIsDrivenByOneOrchestratorOnly) {
    ASSERT_EQ(upload(testing::small_measured_csv())->status, 201);
    ASSERT_EQ(diagnose(testing::quick_diagnosis_options())->status, 202);
    start_orchestrator();   // no worker: it holds the diagnosis while its runs wait
    ASSERT_TRUE(wait_for_status(1, "running", 20));
    std::atomic<bool> stop{false};
    OrchestratorOptions o{InProcessServer::default_config().queue, 0.02, [](const std::string&) {}};
    EXPECT_FALSE(DiagnosisOrchestrator(db_, o).run_one(stop));      // nothing free to take
    EXPECT_FALSE(DiagnosisOrchestrator(db_, o).run_one(stop, 1));
    EXPECT_EQ(diagnosis(1)["resumes"], 0);
    EXPECT_EQ(server_.writer().Post("/api/diagnoses/1/cancel", "", "application/json")->status, 200);
}

TEST_F(DiagnosisApiTest, AFailedRunComesBackAsAFailedResultAndTheDiagnosisStillEnds) {
    ASSERT_EQ(upload(testing::small_measured_csv())->status, 201);
    ASSERT_EQ(diagnose(testing::quick_diagnosis_options())->status, 202);
    // Cancelling the study cancels its own jobs only, so the claim below takes a diagnosis run.
    EXPECT_EQ(body_json(server_.writer().Post("/api/studies/1/cancel", "", "application/json"))["changed"], 8);
    start_orchestrator();
    ASSERT_TRUE(testing::wait_until([&] { return count("SELECT COUNT(*) FROM jobs WHERE diagnosis_id = 1") == 8; }, 20));
    {
        Store store(db_);   // one baseline run fails for good before a worker gets to it
        JobQueue queue(store, InProcessServer::default_config().queue);
        auto claim = queue.claim({"x", "h", "v"});
        ASSERT_TRUE(claim);
        queue.fail(claim->lease_token, "fake: out of memory", true);
    }
    start_worker();
    ASSERT_TRUE(testing::wait_until([&] { return diagnosis(1)["status"] != "running" && diagnosis(1)["status"] != "queued"; }, 60));
    json d = diagnosis(1);
    EXPECT_EQ(d["status"], "done") << d.dump(2);
    EXPECT_EQ(d["jobs"]["failed"], 1);
    // The failed run is a failed result of the engine's contract: noted, that replicate unscored.
    EXPECT_NE(d["report"]["baseline"].dump().find("run failed: fake: out of memory"), std::string::npos);
}

TEST_F(DiagnosisApiTest, TheEmbeddedModeRunsOnlyTheDiagnosisAndResumesAfterAStop) {
    ASSERT_EQ(upload(testing::small_measured_csv())->status, 201);
    ASSERT_EQ(diagnose(testing::quick_diagnosis_options())->status, 202);
    const testing::FakeRunner runner({10, 0.01, ""});
    const QueueConfig queue = InProcessServer::default_config().queue;
    auto quiet = [](const std::string&) {};
    std::atomic<bool> stop{false};
    std::thread stopper([&] {
        testing::wait_until([&] { return diagnosis(1)["progress"]["runs_done"].get<int>() >= 3; }, 30, 0.02);
        stop = true;
    });
    EXPECT_FALSE(run_diagnosis_here(db_, 1, 1, runner, queue, stop, quiet));
    stopper.join();
    json stopped = diagnosis(1);
    EXPECT_EQ(stopped["status"], "running");
    EXPECT_EQ(count("SELECT COUNT(*) FROM diagnoses WHERE owner IS NULL"), 1);   // given back, not lost

    std::atomic<bool> never{false};
    EXPECT_TRUE(run_diagnosis_here(db_, 1, 1, runner, queue, never, quiet));
    json d = diagnosis(1);
    ASSERT_EQ(d["status"], "done") << d.dump(2);
    EXPECT_EQ(d["resumes"], 1);
    const long long runs = d["report"]["runs"].get<long long>();
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE diagnosis_id = 1"), runs);
    EXPECT_EQ(count("SELECT COUNT(*) FROM attempts a JOIN jobs j ON j.id = a.job_id"
                    " WHERE j.diagnosis_id = 1 AND a.state = 'succeeded'"),
              runs);
    // The study's own jobs were not this worker's business.
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE diagnosis_id IS NULL AND state = 'queued'"), 8);
}

TEST_F(DiagnosisApiTest, ASecondDiagnosisWithOtherMeasuredDataRunsNoBaselineRunAgain) {
    ASSERT_EQ(upload(testing::small_measured_csv())->status, 201);
    start_worker(engine_version());
    const json first = diagnose_with_build(1, "build A");
    EXPECT_EQ(first["report"]["runs_reused"], 0);
    const long long first_runs = first["report"]["runs"].get<long long>();
    EXPECT_EQ(jobs_of(first), first_runs);
    EXPECT_EQ(count("SELECT COUNT(*) FROM run_cache"), first_runs);

    // A new version of the measured data (one flow rate changed): the same cases and seeds.
    json data = analysis::to_json(analysis::parse_measured_csv(testing::small_measured_csv()));
    for (json& row : data["rows"])
        if (row["quantity"] == "flow_rate") {
            row["y"] = row["y"].get<double>() * 1.2;
            break;
        }
    ASSERT_EQ(upload(data.dump(), "application/json")->status, 201);
    const json second = diagnose_with_build(1, "build A");
    EXPECT_EQ(second["measured_version"], 2);
    const long long runs = second["report"]["runs"].get<long long>();
    const long long reused = second["report"]["runs_reused"].get<long long>();
    // The 8 baseline runs (4 cases x 2 replicates) are the first diagnosis's first 8 jobs: none
    // is a job again, and every run the second made anew is one the first did not have.
    EXPECT_GE(reused, 8);
    EXPECT_EQ(jobs_of(second) + reused, runs);
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE diagnosis_id = 2 AND case_json IN"
                    " (SELECT case_json FROM jobs WHERE diagnosis_id = 1 ORDER BY id LIMIT 8)"),
              0);
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE diagnosis_id = 2 AND case_json IN"
                    " (SELECT case_json FROM jobs WHERE diagnosis_id = 1)"),
              0);
    EXPECT_EQ(second["report"]["baseline"]["cases"].size(), 4u);
    // Reused or not, the same runs give the same baseline.
    for (int i = 0; i < 4; ++i)
        EXPECT_EQ(second["report"]["baseline"]["cases"][i]["flow_rate"]["simulated_mean"],
                  first["report"]["baseline"]["cases"][i]["flow_rate"]["simulated_mean"]);
    const std::string text = server_.reader().Get("/api/diagnoses/2/report.txt")->body;
    EXPECT_NE(text.find("(" + std::to_string(reused) + " reused from earlier diagnoses)"), std::string::npos) << text;
}

TEST_F(DiagnosisApiTest, AnotherEngineBuildOrACaseChangedInOneFieldIsNotReused) {
    ASSERT_EQ(upload(testing::small_measured_csv())->status, 201);
    start_worker(engine_version());
    const json first = diagnose_with_build(1, "build A");
    ASSERT_GT(count("SELECT COUNT(*) FROM run_cache"), 0);

    const json other_build = diagnose_with_build(1, "build B");
    EXPECT_EQ(other_build["report"]["runs_reused"], 0);
    EXPECT_EQ(jobs_of(other_build), other_build["report"]["runs"].get<long long>());

    // Study 2: study 1 with one field changed (the fill mass); its cases keep their names.
    json changed = testing::small_study_json("changed");
    changed["particles"]["fill_mass_kg"] = 2.3;
    ASSERT_EQ(server_.writer().Post("/api/studies?file=changed.json", changed.dump(), "application/json")->status, 201);
    ASSERT_EQ(upload(testing::small_measured_csv(), "text/csv", 2)->status, 201);
    const json changed_case = diagnose_with_build(2, "build A");
    EXPECT_EQ(changed_case["report"]["runs_reused"], 0);
    EXPECT_EQ(jobs_of(changed_case), changed_case["report"]["runs"].get<long long>());
}

TEST_F(DiagnosisApiTest, TheRunCacheComparesTheWholeKeyAndEntersOnlyThisBuildsRuns) {
    ASSERT_EQ(upload(testing::small_measured_csv())->status, 201);
    start_worker("another commit");   // runs made by a build whose physics this server cannot vouch for
    const json first = diagnose_with_build(1, "build A");
    EXPECT_EQ(count("SELECT COUNT(*) FROM run_cache"), 0);

    Store store(db_);
    std::string case_json, other_json;
    {
        Statement s = store.prepare("SELECT case_json FROM jobs WHERE diagnosis_id = 1 ORDER BY id LIMIT 2");
        ASSERT_TRUE(s.step());
        case_json = s.text(0);
        ASSERT_TRUE(s.step());
        other_json = s.text(0);
    }
    RunCache cache(store, "build A");
    EXPECT_FALSE(store.write([&] { return cache.remember(9, "another commit x"); }));   // not the attempt's build
    EXPECT_TRUE(store.write([&] { return cache.remember(9, "another commit"); }));
    ASSERT_TRUE(cache.find(case_json));
    EXPECT_EQ(cache.find(case_json)->job_id, 9);
    EXPECT_FALSE(RunCache(store, "build B").find(case_json));
    // A row whose digest is another case's (a collision, forged here) never answers for it.
    store.exec("UPDATE run_cache SET key_sha256 = '" + RunCache::key("build A", other_json) + "'");
    EXPECT_FALSE(cache.find(other_json));
    EXPECT_FALSE(cache.find(case_json));
}

TEST_F(DiagnosisApiTest, AFitScaleDiagnosisFitsOnTheShrunkCasesAndReportsTheTransfer) {
    ASSERT_EQ(upload(testing::small_measured_csv())->status, 201);
    json options = testing::quick_diagnosis_options();
    options["fit_scale"] = 0.5;
    ASSERT_EQ(diagnose(options)->status, 202);
    start_orchestrator();
    start_worker();
    ASSERT_TRUE(wait_for_status(1, "done", 60)) << diagnosis(1).dump(2);
    const json report = diagnosis(1)["report"];
    ASSERT_TRUE(report.contains("scale_transfer")) << report.dump(2);
    EXPECT_EQ(report["scale_transfer"]["fit_scale"], 0.5);
    const int reduced = report["scale_transfer"]["runs_reduced"].get<int>();
    const int at_scale = report["scale_transfer"]["runs_at_scale"].get<int>();
    EXPECT_EQ(report["runs"], reduced + at_scale);
    // The study runs at scale 0.02: the fit's runs at 0.01 with the silo shrunk, the confirmation's at 0.02.
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE diagnosis_id = 1 AND json_extract(case_json, '$.scale') = 0.01"
                    " AND json_extract(case_json, '$.scale_geometry') = 1"),
              reduced);
    EXPECT_EQ(count("SELECT COUNT(*) FROM jobs WHERE diagnosis_id = 1 AND json_extract(case_json, '$.scale') = 0.02"), at_scale);
    EXPECT_EQ(report["scale_transfer"]["confirmations"].size(), report["causes"].size());
    const std::string text = server_.reader().Get("/api/diagnoses/1/report.txt")->body;
    EXPECT_EQ(text.rfind("SCALE TRANSFER: ", 0), 0u) << text;
}

}  // namespace
}  // namespace granary::server
