#pragma once
// Connections for concurrent request threads: each request borrows its own Store (SQLite
// connections must not be shared across threads mid-transaction); WAL lets readers overlap.
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "store/store.hpp"

namespace granary::server {

class StorePool {
public:
    explicit StorePool(std::string db_path) : path_(std::move(db_path)) { give_back(std::make_unique<Store>(path_)); }

    class Lease {
    public:
        Lease(StorePool& pool, std::unique_ptr<Store> store) : pool_(pool), store_(std::move(store)) {}
        ~Lease() {
            if (store_) pool_.give_back(std::move(store_));
        }
        Lease(Lease&&) = default;
        Store& operator*() { return *store_; }
        Store* operator->() { return store_.get(); }

    private:
        StorePool& pool_;
        std::unique_ptr<Store> store_;
    };

    Lease acquire() {
        {
            std::lock_guard lock(mutex_);
            if (!free_.empty()) {
                auto store = std::move(free_.back());
                free_.pop_back();
                return Lease(*this, std::move(store));
            }
        }
        return Lease(*this, std::make_unique<Store>(path_));
    }

    const std::string& path() const { return path_; }

private:
    void give_back(std::unique_ptr<Store> store) {
        std::lock_guard lock(mutex_);
        free_.push_back(std::move(store));
    }

    std::string path_;
    std::mutex mutex_;
    std::vector<std::unique_ptr<Store>> free_;
};

}  // namespace granary::server
