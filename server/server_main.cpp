// granary-server: the queue and results over HTTP.
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <thread>

#include "command_line.hpp"
#include "api/diagnosis_service.hpp"
#include "http/http_server.hpp"
#include "api/http_api.hpp"
#include "process/server_config.hpp"
#include "process/stop_signals.hpp"
#include "jobs/worker.hpp"

int main(int argc, char** argv) {
    using namespace granary::server;
    ServerConfig config;
    try {
        config = load_server_config(granary::cli::to_args(argc, argv));
    } catch (const granary::cli::InfoRequested& info) {
        return granary::cli::report_info(info);
    } catch (const granary::cli::UsageError& e) {
        return granary::cli::report_usage_error(e, "granary-server");
    }
    try {
        std::mutex mutex;
        std::condition_variable stopped;
        bool stopping = false;
        std::atomic<http::Server*> serving{nullptr};
        // Before any other thread starts (they inherit its blocked signal mask).
        StopSignals signals([&] {
            {
                std::lock_guard lock(mutex);
                stopping = true;
            }
            stopped.notify_all();
            if (auto* server = serving.load()) server->stop();
        });

        HttpApi api(config.db_path, config.api);   // opens the database and applies migrations
        http::Router router;
        api.install(router);
        http::Limits limits = config.http;
        limits.user_threads = config.threads;
        // Room for every connection the limits allow, besides the database and log files.
        if (rlimit files{}; getrlimit(RLIMIT_NOFILE, &files) == 0) {
            rlim_t wanted = static_cast<rlim_t>(limits.max_connections) + 64;
            if (files.rlim_cur < wanted) {
                files.rlim_cur = std::min(wanted, files.rlim_max);
                setrlimit(RLIMIT_NOFILE, &files);
            }
        }
        http::Server http(router, limits);
        serving = &http;
        {
            std::lock_guard lock(mutex);
            if (stopping) http.stop();   // a signal came before the server existed
        }
        const int port = http.bind(config.host, config.port);
        if (!config.port_file.empty()) {
            std::ofstream out(config.port_file + ".tmp");
            out << port << "\n";
            out.close();
            std::rename((config.port_file + ".tmp").c_str(), config.port_file.c_str());
        }
        std::fprintf(stderr, "granary-server %s: http://%s:%d, database %s\n", engine_version(), config.host.c_str(),
                     port, config.db_path.c_str());
        if (config.token_generated)
            std::fprintf(stderr, "granary-server: no token configured; writes need this one (set GRANARY_TOKEN to "
                                 "choose): %s\n",
                         config.api.token.c_str());

        // Expired leases go back to the queue even when no worker is claiming.
        std::thread reaper([&] {
            auto period = std::chrono::duration<double>(std::max(0.5, config.api.queue.lease_s / 4));
            std::unique_lock lock(mutex);
            while (!stopping) {
                lock.unlock();
                try {
                    if (int n = api.reap_expired()) std::fprintf(stderr, "granary-server: %d lease(s) expired\n", n);
                } catch (const std::exception& e) {
                    std::fprintf(stderr, "granary-server: lease reaper: %s\n", e.what());
                }
                lock.lock();
                stopped.wait_for(lock, period, [&] { return stopping; });
            }
        });
        // Diagnoses are driven here, one at a time; their runs go through the queue to the workers.
        // One left running by an earlier server (stopped or crashed) is taken up again.
        std::atomic<bool> stop_diagnoses{false};
        OrchestratorOptions orchestrator_options;
        orchestrator_options.queue = config.api.queue;
        DiagnosisOrchestrator orchestrator(config.db_path, orchestrator_options);
        std::thread diagnoses([&] { orchestrator.run(stop_diagnoses); });
        http.run();
        serving = nullptr;
        {
            std::lock_guard lock(mutex);
            stopping = true;
        }
        stopped.notify_all();
        stop_diagnoses = true;
        reaper.join();
        diagnoses.join();
        std::fprintf(stderr, "granary-server: stopped\n");
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "granary-server: %s\n", e.what());
        return 1;
    }
}
