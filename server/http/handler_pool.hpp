#pragma once
// A fixed set of threads running complete requests' handlers, with a bounded queue: when it is
// full the connection layer answers 503 at once instead of letting the backlog grow.
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace granary::server::http {

class HandlerPool {
public:
    HandlerPool(int threads, std::size_t max_queued);
    ~HandlerPool();
    HandlerPool(const HandlerPool&) = delete;
    HandlerPool& operator=(const HandlerPool&) = delete;

    // False when the queue is full or the pool is shutting down.
    bool submit(std::function<void()> task);
    // Lets running tasks finish, drops queued ones, joins the threads.
    void shutdown();

private:
    std::size_t max_queued_;
    std::mutex mutex_;
    std::condition_variable ready_;
    std::deque<std::function<void()>> queue_;
    std::size_t idle_ = 0;   // threads waiting for a task
    bool stopping_ = false;
    std::vector<std::thread> threads_;
};

}  // namespace granary::server::http
