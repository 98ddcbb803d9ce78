#include "process/stop_signals.hpp"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>

namespace granary::server {

namespace {

std::atomic<bool> g_closing{false};

sigset_t stop_set() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    return set;
}

}  // namespace

StopSignals::StopSignals(std::function<void()> on_stop) : on_stop_(std::move(on_stop)) {
    sigset_t set = stop_set();
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    thread_ = std::thread([this, set] {
        int received = 0;
        for (int count = 0;; ++count) {
            if (sigwait(&set, &received) != 0) continue;
            if (g_closing.load()) return;
            if (count == 0) {
                on_stop_();
            } else {
                std::fprintf(stderr, "second signal: exiting without cleanup\n");
                std::_Exit(128 + received);
            }
        }
    });
}

StopSignals::~StopSignals() {
    g_closing = true;
    pthread_kill(thread_.native_handle(), SIGTERM);   // wakes sigwait; it sees g_closing
    thread_.join();
    g_closing = false;
}

}  // namespace granary::server
