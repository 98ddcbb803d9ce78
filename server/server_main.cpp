// granary-server: the queue and results over HTTP.
#include <httplib.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <thread>

#include "cli_args.hpp"
#include "diagnosis_service.hpp"
#include "http_api.hpp"
#include "server_config.hpp"
#include "stop_signals.hpp"
#include "worker.hpp"

int main(int argc, char** argv) {
    using namespace granary::server;
    ServerConfig config;
    try {
        config = load_server_config(to_args(argc, argv));
    } catch (const granary::cli::InfoRequested& info) {
        return granary::cli::report_info(info);
    } catch (const granary::cli::UsageError& e) {
        return granary::cli::report_usage_error(e, "granary-server");
    }
    try {
        httplib::Server http;
        std::mutex mutex;
        std::condition_variable stopped;
        bool stopping = false;
        StopSignals signals([&] {
            {
                std::lock_guard lock(mutex);
                stopping = true;
            }
            stopped.notify_all();
            http.stop();
        });

        HttpApi api(config.db_path, config.api);   // opens the database and applies migrations
        api.install(http);
        http.new_task_queue = [threads = config.threads] { return new httplib::ThreadPool(threads); };
        http.set_read_timeout(15, 0);   // a stalled client cannot hold a request thread for long
        http.set_write_timeout(60, 0);

        int port = config.port;
        if (port == 0) {
            port = http.bind_to_any_port(config.host);
            if (port < 0) throw std::runtime_error("cannot bind " + config.host);
        } else if (!http.bind_to_port(config.host, port)) {
            throw std::runtime_error("cannot bind " + config.host + ":" + std::to_string(port) +
                                     " (in use, or not an address of this machine)");
        }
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
        bool ok = http.listen_after_bind();
        {
            std::lock_guard lock(mutex);
            stopping = true;
        }
        stopped.notify_all();
        stop_diagnoses = true;
        reaper.join();
        diagnoses.join();
        std::fprintf(stderr, "granary-server: stopped\n");
        (void)ok;   // false after stop() too; a failed bind was reported above
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "granary-server: %s\n", e.what());
        return 1;
    }
}
