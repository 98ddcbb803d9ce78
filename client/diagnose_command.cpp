#include "diagnose_command.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include "backend.hpp"
#include "diagnosis_service.hpp"
#include "exit_codes.hpp"
#include "local_job_source.hpp"
#include "printing.hpp"
#include "stop_signals.hpp"
#include "store.hpp"

namespace granary::client {

using nlohmann::json;

namespace {

bool ended(const json& d) { return d["status"] != "queued" && d["status"] != "running"; }

}  // namespace

json wait_for_diagnosis(Backend& backend, std::int64_t id, double poll_s) {
    std::string last;
    for (;;) {
        json d = backend.diagnosis(id);
        std::string line = format_diagnosis_progress(d);
        if (line != last) std::fprintf(stderr, "granary: %s", line.c_str());
        last = line;
        if (ended(d)) return d;
        std::this_thread::sleep_for(std::chrono::duration<double>(poll_s));
    }
}

bool run_diagnosis_here(const std::string& db, std::int64_t study_id, std::int64_t diagnosis_id,
                        const server::CaseRunner& runner, const server::QueueConfig& queue) {
    std::atomic<bool> interrupted{false}, worker_stop{false};
    server::StopSignals signals([&] {
        std::fprintf(stderr, "granary: stopping; checkpointing the running job (Ctrl-C again to quit at once)\n");
        interrupted = true;
        worker_stop = true;
    });
    auto log = [](const std::string& line) { std::fprintf(stderr, "granary: %s\n", line.c_str()); };
    std::thread orchestrator([&] {
        server::OrchestratorOptions options{queue, 0.1, log};
        try {
            if (!server::DiagnosisOrchestrator(db, options).run_one(interrupted, diagnosis_id))
                log("diagnosis " + std::to_string(diagnosis_id) + " is not open here (ended, or driven by a server)");
        } catch (const std::exception& e) {
            log(std::string("diagnosis: ") + e.what());
        }
        worker_stop = true;
    });
    server::LocalJobSource source(db, queue, study_id);
    server::WorkerOptions options;
    options.checkpoint_dir = server::checkpoint_dir_for(db);
    options.progress_log_every_s = 30;
    options.idle_poll_s = 0.1;
    options.log = log;
    server::WorkerIdentity who{server::make_worker_id(), server::host_name(), server::engine_version()};
    server::Worker(source, runner, who, options, worker_stop).run();
    orchestrator.join();
    return !interrupted.load();
}

int finish_diagnosis(Backend& backend, const json& d, bool as_json) {
    const std::int64_t id = d["id"].get<std::int64_t>();
    if (as_json) {
        std::printf("%s\n", d.dump(2).c_str());
    } else if (d["status"] == "done") {
        std::printf("%s", backend.diagnosis_report_text(id).c_str());
    } else {
        std::printf("%s", format_diagnosis(d).c_str());
    }
    return d["status"] == "done" ? exit_code::ok : exit_code::jobs_failed;
}

}  // namespace granary::client
