#pragma once
// A worker that takes its jobs from an in-process server over loopback HTTP, as granary-worker
// does, with the fake runner in place of the engine.
#include <atomic>
#include <string>

#include "fake_runner.hpp"
#include "jobs/http_job_source.hpp"
#include "in_process_server.hpp"
#include "jobs/worker.hpp"

namespace granary::testing {

// Runs every queued job of the server (three fake steps each) and returns once none is left.
inline server::WorkerStats run_all_jobs_over_http(const InProcessServer& server, const std::string& checkpoint_dir) {
    server::HttpJobSource source(server.url(), InProcessServer::kToken);
    server::WorkerOptions o;
    o.exit_when_drained = true;
    o.checkpoint_dir = checkpoint_dir;
    o.heartbeat_every_s = 0.05;
    o.log = [](const std::string&) {};
    std::atomic<bool> stop{false};
    return server::Worker(source, FakeRunner({3, 0.001, ""}), {"w", "h", "v"}, o, stop).run();
}

}  // namespace granary::testing
