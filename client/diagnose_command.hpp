#pragma once
// granary diagnose: waiting for a diagnosis (either mode) and the embedded mode (--db): the
// orchestrator and a worker in this process, on the database file, until the diagnosis ends;
// running the same command again resumes it, as granary run does.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "store/queue.hpp"
#include "jobs/worker.hpp"

namespace granary::client {

class Backend;

// Polls until the diagnosis has ended (done, failed, cancelled), printing a progress line to
// stderr whenever it changes; returns its last state.
nlohmann::json wait_for_diagnosis(Backend& backend, std::int64_t diagnosis_id, double poll_s = 1.0);

// server::run_diagnosis_here with SIGINT/SIGTERM as the stop request. False when interrupted.
bool run_diagnosis_with_signals(const std::string& db, std::int64_t study_id, std::int64_t diagnosis_id,
                                const server::CaseRunner& runner);

// The exit code and the report (to stdout) of an ended diagnosis.
int finish_diagnosis(Backend& backend, const nlohmann::json& diagnosis, bool as_json);

}  // namespace granary::client
