#pragma once
// Granary's HTTP/1.1 connection layer. One thread runs an epoll loop that accepts
// connections and reads every request incrementally (RequestReader), so a slow or huge
// request costs a buffer, not a thread; deadlines, sizes and connection counts are bounded
// (Limits). Complete requests go to handler threads: /api/worker/* to a pool of its own, so
// user traffic can never starve a worker's heartbeats, the rest to the user pool. Responses
// come back to the loop, which writes them without blocking, under a write deadline. A request
// the router's admission handler refuses (no token) is answered by the loop itself and never
// takes a handler thread's place.
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "http/handler_pool.hpp"
#include "http/limits.hpp"
#include "http/router.hpp"

namespace granary::server::http {

class Server {
public:
    Server(const Router& router, Limits limits);
    ~Server();
    Server(const Server&) = delete;
    Server& operator=(const Server&) = delete;

    // Listens on host:port (0: any free port); returns the port. Connections queue from here on.
    int bind(const std::string& host, int port);
    // Serves until stop(); then lets running handlers finish, sends their answers where the
    // socket takes them at once, and closes every connection.
    void run();
    // From any thread.
    void stop();

private:
    struct Connection;
    struct Completion {
        int fd;
        std::uint64_t id;
        std::string head, body;
        bool close;
    };

    void accept_all();
    void refuse_at_accept(int fd, const std::string& reason);
    void on_event(Connection& c, std::uint32_t events);
    void read_some(Connection& c);
    void take_input(Connection& c, const char* data, std::size_t size);
    void dispatch(Connection& c);
    static Completion completion_of(int fd, std::uint64_t id, httplib::Response& res, bool keep_alive, bool head_only);
    void take_pipelined();
    void refuse(Connection& c, int status, const std::string& field, const std::string& reason);
    void respond(Connection& c, std::string head, std::string body, bool close, bool linger);
    void write_some(Connection& c);
    void after_response(Connection& c);
    void discard_input(Connection& c);
    void watch(Connection& c, std::uint32_t events);
    void close_connection(int fd);
    void take_completions();
    void sweep_deadlines();
    void completed(Completion done);

    const Router& router_;
    Limits limits_;
    int listen_fd_ = -1, epoll_fd_ = -1, wake_fd_ = -1;
    bool listening_paused_ = false;
    std::string local_addr_;
    int local_port_ = 0;
    std::atomic<bool> stopping_{false};
    std::uint64_t next_id_ = 1;
    std::unordered_map<int, std::unique_ptr<Connection>> connections_;
    std::unordered_map<std::string, int> per_client_;
    std::vector<char> read_buffer_;
    std::mutex completions_mutex_;
    std::vector<Completion> completions_;
    std::vector<std::pair<int, std::uint64_t>> pipelined_;   // connections (fd, id) with pending input to take
    std::unique_ptr<HandlerPool> worker_pool_, user_pool_;
};

}  // namespace granary::server::http
