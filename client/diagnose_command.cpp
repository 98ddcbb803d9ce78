#include "diagnose_command.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include "backend.hpp"
#include "api/diagnosis_service.hpp"
#include "exit_codes.hpp"
#include "printing.hpp"
#include "process/stop_signals.hpp"
#include "store/store.hpp"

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

bool run_diagnosis_with_signals(const std::string& db, std::int64_t study_id, std::int64_t diagnosis_id,
                                const server::CaseRunner& runner) {
    std::atomic<bool> interrupted{false};
    server::StopSignals signals([&] {
        std::fprintf(stderr, "granary: stopping; checkpointing the running job (Ctrl-C again to quit at once)\n");
        interrupted = true;
    });
    server::WorkerOptions options;
    options.progress_log_every_s = 30;
    return server::run_diagnosis_here(db, study_id, diagnosis_id, runner, server::QueueConfig{}, interrupted,
                                      [](const std::string& line) { std::fprintf(stderr, "granary: %s\n", line.c_str()); },
                                      options);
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
