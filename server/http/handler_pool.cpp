#include "http/handler_pool.hpp"

namespace granary::server::http {

HandlerPool::HandlerPool(int threads, std::size_t max_queued) : max_queued_(max_queued) {
    idle_ = static_cast<std::size_t>(threads);   // a thread not started yet is as free as one waiting
    for (int i = 0; i < threads; ++i)
        threads_.emplace_back([this] {
            for (;;) {
                std::function<void()> task;
                {
                    std::unique_lock lock(mutex_);
                    ready_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
                    if (stopping_) return;
                    task = std::move(queue_.front());
                    queue_.pop_front();
                    --idle_;
                }
                task();
                std::lock_guard lock(mutex_);
                ++idle_;
            }
        });
}

HandlerPool::~HandlerPool() { shutdown(); }

bool HandlerPool::submit(std::function<void()> task) {
    {
        std::lock_guard lock(mutex_);
        // Tasks that idle threads are about to take do not count as waiting.
        if (stopping_ || queue_.size() >= max_queued_ + idle_) return false;
        queue_.push_back(std::move(task));
    }
    ready_.notify_one();
    return true;
}

void HandlerPool::shutdown() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
        queue_.clear();
    }
    ready_.notify_all();
    for (auto& t : threads_)
        if (t.joinable()) t.join();
}

}  // namespace granary::server::http
