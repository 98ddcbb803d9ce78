#include "http/http_server.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <optional>
#include <stdexcept>

#include "http/request_reader.hpp"

namespace granary::server::http {

namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kReadChunk = 64 << 10;
constexpr int kReadsPerEvent = 4;                   // then other connections get their turn
constexpr auto kLinger = std::chrono::seconds(2);   // reading (and dropping) after a refusal, so the client sees it
constexpr auto kSweepPeriod = std::chrono::milliseconds(100);
constexpr const char* kWorkerPrefix = "/api/worker/";

std::string seconds_text(double s) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", s);
    return text;
}

Clock::duration seconds(double s) { return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s)); }

const char* status_text(int status) {
    switch (status) {
        case 100: return "Continue";
        case 200: return "OK";
        case 201: return "Created";
        case 202: return "Accepted";
        case 204: return "No Content";
        case 304: return "Not Modified";
        case 400: return "Bad Request";
        case 401: return "Unauthorized";
        case 403: return "Forbidden";
        case 404: return "Not Found";
        case 405: return "Method Not Allowed";
        case 408: return "Request Timeout";
        case 409: return "Conflict";
        case 413: return "Content Too Large";
        case 414: return "URI Too Long";
        case 417: return "Expectation Failed";
        case 431: return "Request Header Fields Too Large";
        case 500: return "Internal Server Error";
        case 501: return "Not Implemented";
        case 503: return "Service Unavailable";
        case 505: return "HTTP Version Not Supported";
        default: return "Status";
    }
}

bool iequals(const std::string& a, const char* b) { return strcasecmp(a.c_str(), b) == 0; }

// The status line and headers of a response; the connection layer owns the framing headers.
std::string response_head(const httplib::Response& res, std::size_t body_bytes, bool keep_alive) {
    int status = res.status < 100 || res.status > 599 ? 500 : res.status;
    std::string head = "HTTP/1.1 " + std::to_string(status) + " " + status_text(status) + "\r\n";
    for (const auto& [name, value] : res.headers) {
        if (iequals(name, "Content-Length") || iequals(name, "Connection") || iequals(name, "Transfer-Encoding"))
            continue;
        if (name.find_first_of("\r\n:") != std::string::npos || value.find_first_of("\r\n") != std::string::npos)
            continue;   // never let a handler's value split the response
        head += name + ": " + value + "\r\n";
    }
    head += "Content-Length: " + std::to_string(body_bytes) + "\r\n";
    head += keep_alive ? "Connection: keep-alive\r\n\r\n" : "Connection: close\r\n\r\n";
    return head;
}

std::pair<std::string, int> peer_of(const sockaddr_storage& addr) {
    char text[INET6_ADDRSTRLEN] = "";
    int port = -1;
    if (addr.ss_family == AF_INET) {
        const auto& a = reinterpret_cast<const sockaddr_in&>(addr);
        inet_ntop(AF_INET, &a.sin_addr, text, sizeof text);
        port = ntohs(a.sin_port);
    } else if (addr.ss_family == AF_INET6) {
        const auto& a = reinterpret_cast<const sockaddr_in6&>(addr);
        inet_ntop(AF_INET6, &a.sin6_addr, text, sizeof text);
        port = ntohs(a.sin6_port);
    }
    return {text, port};
}

}  // namespace

struct Server::Connection {
    enum class Phase { reading, handling, writing, lingering };

    Connection(int fd_, std::uint64_t id_, std::string address_, int port_, const Limits& limits, std::size_t max_body)
        : fd(fd_), id(id_), address(std::move(address_)), port(port_) {
        reader.emplace(limits, max_body);
    }

    int fd;
    std::uint64_t id;   // fds are reused; a completion for a closed connection must not reach its successor
    std::string address;
    int port;
    Phase phase = Phase::reading;
    std::optional<RequestReader> reader;
    bool in_body = false;
    int served = 0;
    std::string pending;   // bytes that arrived after the request being handled (pipelining)
    std::string out_head, out_body;
    std::size_t out_pos = 0;
    bool close_after_write = false, linger_after_write = false;
    Clock::time_point deadline;
};

Server::Server(const Router& router, Limits limits) : router_(router), limits_(limits), read_buffer_(kReadChunk) {
    epoll_fd_ = epoll_create1(EPOLL_CLOEXEC);
    wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (epoll_fd_ < 0 || wake_fd_ < 0) throw std::runtime_error(std::string("epoll: ") + std::strerror(errno));
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.fd = wake_fd_;
    epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, wake_fd_, &ev);
    worker_pool_ = std::make_unique<HandlerPool>(limits_.worker_threads, limits_.max_queued_requests);
    user_pool_ = std::make_unique<HandlerPool>(limits_.user_threads, limits_.max_queued_requests);
}

Server::~Server() {
    worker_pool_->shutdown();
    user_pool_->shutdown();
    for (auto& [fd, c] : connections_) ::close(fd);
    if (listen_fd_ >= 0) ::close(listen_fd_);
    ::close(wake_fd_);
    ::close(epoll_fd_);
}

int Server::bind(const std::string& host, int port) {
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
    addrinfo* found = nullptr;
    std::string service = std::to_string(port);
    if (int rc = getaddrinfo(host.c_str(), service.c_str(), &hints, &found); rc != 0)
        throw std::runtime_error("cannot bind " + host + ": " + gai_strerror(rc));
    std::string error = "no address";
    for (addrinfo* a = found; a && listen_fd_ < 0; a = a->ai_next) {
        int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
        if (fd < 0) continue;
        int yes = 1;
        setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);   // a restarted server gets its port back
        if (::bind(fd, a->ai_addr, a->ai_addrlen) == 0 && ::listen(fd, SOMAXCONN) == 0) {
            listen_fd_ = fd;
        } else {
            error = std::strerror(errno);
            ::close(fd);
        }
    }
    freeaddrinfo(found);
    if (listen_fd_ < 0)
        throw std::runtime_error("cannot bind " + host + ":" + service + " (" + error +
                                 "; in use, or not an address of this machine)");
    sockaddr_storage addr{};
    socklen_t len = sizeof addr;
    getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    std::tie(local_addr_, local_port_) = peer_of(addr);
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.fd = listen_fd_;
    epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, listen_fd_, &ev);
    return local_port_;
}

void Server::stop() {
    stopping_ = true;
    std::uint64_t one = 1;
    [[maybe_unused]] auto n = ::write(wake_fd_, &one, sizeof one);
}

void Server::run() {
    if (listen_fd_ < 0) throw std::runtime_error("Server::run before bind");
    std::vector<epoll_event> events(256);
    auto last_sweep = Clock::now();
    while (!stopping_) {
        const int wait_ms = pipelined_.empty()
                                ? static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(kSweepPeriod).count())
                                : 0;
        int n = epoll_wait(epoll_fd_, events.data(), static_cast<int>(events.size()), wait_ms);
        if (n < 0 && errno != EINTR) throw std::runtime_error(std::string("epoll_wait: ") + std::strerror(errno));
        for (int i = 0; i < n; ++i) {
            int fd = events[i].data.fd;
            if (fd == listen_fd_) {
                accept_all();
            } else if (fd == wake_fd_) {
                std::uint64_t count;
                while (::read(wake_fd_, &count, sizeof count) > 0) {
                }
                take_completions();
            } else if (auto it = connections_.find(fd); it != connections_.end()) {
                on_event(*it->second, events[i].events);
            }
        }
        take_pipelined();
        if (Clock::now() - last_sweep >= kSweepPeriod) {
            sweep_deadlines();
            last_sweep = Clock::now();
        }
    }
    // Handlers still running finish and their answers get one write attempt (a worker's
    // "complete" that was stored should not look lost); queued requests are dropped.
    ::close(listen_fd_);
    listen_fd_ = -1;
    worker_pool_->shutdown();
    user_pool_->shutdown();
    take_completions();
    std::vector<int> fds;
    for (auto& [fd, c] : connections_) fds.push_back(fd);
    for (int fd : fds) close_connection(fd);
}

void Server::accept_all() {
    for (;;) {
        sockaddr_storage addr{};
        socklen_t len = sizeof addr;
        int fd = accept4(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0) {
            if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS || errno == ENOMEM) {
                // Out of descriptors: stop polling the listener until the next sweep instead of spinning on it.
                epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, listen_fd_, nullptr);
                listening_paused_ = true;
                std::fprintf(stderr, "granary-server: accept: %s\n", std::strerror(errno));
            }
            return;
        }
        auto [address, port] = peer_of(addr);
        if (static_cast<int>(connections_.size()) >= limits_.max_connections) {
            refuse_at_accept(fd, "the server has its maximum of " + std::to_string(limits_.max_connections) +
                                     " connections open; retry shortly");
            continue;
        }
        int& mine = per_client_[address];
        if (mine >= limits_.max_connections_per_client) {
            refuse_at_accept(fd, address + " has its maximum of " + std::to_string(limits_.max_connections_per_client) +
                                     " connections open");
            continue;
        }
        ++mine;
        int yes = 1;
        setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
        auto c = std::make_unique<Connection>(fd, next_id_++, address, port, limits_, router_.payload_max_length());
        c->deadline = Clock::now() + seconds(limits_.header_timeout_s);
        epoll_event ev{};
        ev.events = EPOLLIN;
        ev.data.fd = fd;
        epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, fd, &ev);
        connections_.emplace(fd, std::move(c));
    }
}

// Over a connection bound: one write attempt of a 503, then close. No state is kept for it.
void Server::refuse_at_accept(int fd, const std::string& reason) {
    httplib::Request none;
    httplib::Response res = router_.refusal(none, 503, "connections", reason);
    res.set_header("Retry-After", "1");
    std::string bytes = response_head(res, res.body.size(), false) + res.body;
    // Whatever the client already sent is read first: closing with unread input would reset
    // the connection and could destroy the 503 before the client reads it.
    while (::recv(fd, read_buffer_.data(), read_buffer_.size(), MSG_DONTWAIT) > 0) {
    }
    [[maybe_unused]] auto n = ::send(fd, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    ::shutdown(fd, SHUT_WR);
    ::close(fd);
}

void Server::watch(Connection& c, std::uint32_t events) {
    epoll_event ev{};
    ev.events = events;
    ev.data.fd = c.fd;
    epoll_ctl(epoll_fd_, EPOLL_CTL_MOD, c.fd, &ev);
}

void Server::close_connection(int fd) {
    auto it = connections_.find(fd);
    if (it == connections_.end()) return;
    auto client = per_client_.find(it->second->address);
    if (client != per_client_.end() && --client->second <= 0) per_client_.erase(client);
    epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, fd, nullptr);
    ::close(fd);
    connections_.erase(it);
}

void Server::on_event(Connection& c, std::uint32_t events) {
    if (events & EPOLLERR) return close_connection(c.fd);
    switch (c.phase) {
        case Connection::Phase::reading:
            if (events & (EPOLLIN | EPOLLHUP)) read_some(c);
            break;
        case Connection::Phase::writing:
            if (events & EPOLLOUT) write_some(c);
            else if (events & EPOLLHUP) close_connection(c.fd);
            break;
        case Connection::Phase::lingering:
            if (events & (EPOLLIN | EPOLLHUP)) discard_input(c);
            break;
        case Connection::Phase::handling:
            // Both directions are gone: nobody is left to answer. (A half-close is a legal
            // end of a request and reports no HUP.)
            if (events & EPOLLHUP) close_connection(c.fd);
            break;
    }
}

void Server::read_some(Connection& c) {
    const int fd = c.fd;
    for (int i = 0; i < kReadsPerEvent; ++i) {
        ssize_t n = ::recv(fd, read_buffer_.data(), read_buffer_.size(), 0);
        if (n == 0) {
            // The client finished sending. Between requests that is the end; mid-request it may
            // still read (a half-close), so it is told what was wrong.
            if (!c.reader || !c.reader->started()) return close_connection(fd);
            return refuse(c, 400, "request",
                          c.in_body ? "the connection ended before the body was complete"
                                    : "the connection ended before the headers were complete");
        }
        if (n < 0) {
            if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return;
            return close_connection(fd);
        }
        take_input(c, read_buffer_.data(), static_cast<std::size_t>(n));
        auto it = connections_.find(fd);
        // Answered at once (refused at admission) with pipelined input left: that goes first.
        if (it == connections_.end() || it->second.get() != &c || c.phase != Connection::Phase::reading ||
            !c.pending.empty())
            return;
    }
}

void Server::take_input(Connection& c, const char* data, std::size_t size) {
    RequestReader& reader = *c.reader;
    const bool was_started = reader.started();
    std::size_t used = reader.feed(data, size);
    // A keep-alive connection waited under the idle limit; its next request's header clock starts now.
    if (!was_started && reader.started() && c.served > 0) c.deadline = Clock::now() + seconds(limits_.header_timeout_s);
    switch (reader.state()) {
        case RequestReader::State::head: break;
        case RequestReader::State::body:
            if (!c.in_body) {
                c.in_body = true;
                c.deadline = Clock::now() + seconds(limits_.body_timeout_s);
                if (reader.expects_continue()) {
                    static const std::string go_on = "HTTP/1.1 100 Continue\r\n\r\n";
                    // 25 bytes to a socket that has sent us a request and read nothing yet: they fit.
                    if (::send(c.fd, go_on.data(), go_on.size(), MSG_DONTWAIT | MSG_NOSIGNAL) !=
                        static_cast<ssize_t>(go_on.size()))
                        return close_connection(c.fd);
                }
            }
            break;
        case RequestReader::State::complete:
            c.pending.assign(data + used, size - used);
            dispatch(c);
            break;
        case RequestReader::State::failed:
            refuse(c, reader.error_status(), reader.error_field(), reader.error_reason());
            break;
    }
}

Server::Completion Server::completion_of(int fd, std::uint64_t id, httplib::Response& res, bool keep_alive,
                                         bool head_only) {
    std::string body = head_only ? std::string() : std::move(res.body);
    std::size_t length = head_only ? res.body.size() : body.size();
    return {fd, id, response_head(res, length, keep_alive), std::move(body), !keep_alive};
}

void Server::dispatch(Connection& c) {
    RequestReader& reader = *c.reader;
    const bool head_only = reader.head_only();
    httplib::Request req = std::move(reader.request());
    req.remote_addr = c.address;
    req.remote_port = c.port;
    req.local_addr = local_addr_;
    req.local_port = local_port_;
    const bool keep_alive = reader.keep_alive() && c.served + 1 < limits_.max_keep_alive_requests;
    c.phase = Connection::Phase::handling;
    watch(c, 0);
    // Refused here, it never takes a place in a pool's queue: a flood without a token costs
    // this loop a header check each and cannot crowd out the workers' heartbeats.
    if (std::optional<httplib::Response> refused = router_.admit(req)) {
        Completion d = completion_of(c.fd, c.id, *refused, keep_alive, head_only);
        return respond(c, std::move(d.head), std::move(d.body), d.close, false);
    }
    HandlerPool& pool = req.path.rfind(kWorkerPrefix, 0) == 0 ? *worker_pool_ : *user_pool_;
    bool queued = pool.submit([this, fd = c.fd, id = c.id, keep_alive, head_only, req = std::move(req)]() mutable {
        httplib::Response res;
        try {
            router_.handle(req, res);
        } catch (...) {   // the error handlers themselves failed: a bare 500, never a dead thread
            res = httplib::Response();
            res.status = 500;
            res.set_content("{\"error\": {\"field\": \"server\", \"reason\": \"internal error\"}}\n", "application/json");
        }
        completed(completion_of(fd, id, res, keep_alive, head_only));
    });
    if (!queued)
        refuse(c, 503, "server",
               "busy: " + std::to_string(limits_.max_queued_requests) + " requests wait for a handler; retry shortly");
}

void Server::completed(Completion done) {
    {
        std::lock_guard lock(completions_mutex_);
        completions_.push_back(std::move(done));
    }
    std::uint64_t one = 1;
    [[maybe_unused]] auto n = ::write(wake_fd_, &one, sizeof one);
}

void Server::take_completions() {
    std::vector<Completion> done;
    {
        std::lock_guard lock(completions_mutex_);
        done.swap(completions_);
    }
    for (auto& d : done) {
        auto it = connections_.find(d.fd);
        if (it == connections_.end() || it->second->id != d.id) continue;   // closed meanwhile
        respond(*it->second, std::move(d.head), std::move(d.body), d.close, false);
    }
}

void Server::refuse(Connection& c, int status, const std::string& field, const std::string& reason) {
    httplib::Request partial;   // what the error handler may name: never the body
    if (c.reader) {
        const httplib::Request& read = c.reader->request();
        partial.method = read.method;
        partial.path = read.path;
        partial.target = read.target;
        partial.version = read.version;
        partial.headers = read.headers;
    }
    partial.remote_addr = c.address;
    partial.remote_port = c.port;
    httplib::Response res = router_.refusal(partial, status, field, reason);
    c.reader.reset();   // frees whatever was read of the request
    std::string head = response_head(res, res.body.size(), false);
    respond(c, std::move(head), std::move(res.body), true, true);
}

void Server::respond(Connection& c, std::string head, std::string body, bool close, bool linger) {
    c.phase = Connection::Phase::writing;
    c.out_head = std::move(head);
    c.out_body = std::move(body);
    c.out_pos = 0;
    c.close_after_write = close;
    c.linger_after_write = linger;
    c.deadline = Clock::now() + seconds(limits_.write_timeout_s);
    write_some(c);
}

void Server::write_some(Connection& c) {
    for (;;) {
        const std::size_t total = c.out_head.size() + c.out_body.size();
        if (c.out_pos >= total) break;
        const bool in_head = c.out_pos < c.out_head.size();
        const char* at = in_head ? c.out_head.data() + c.out_pos : c.out_body.data() + (c.out_pos - c.out_head.size());
        std::size_t left = in_head ? c.out_head.size() - c.out_pos : total - c.out_pos;
        int flags = MSG_NOSIGNAL | (in_head && !c.out_body.empty() ? MSG_MORE : 0);
        ssize_t n = ::send(c.fd, at, left, flags);
        if (n < 0) {
            if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return watch(c, EPOLLOUT);
            return close_connection(c.fd);
        }
        c.out_pos += static_cast<std::size_t>(n);
    }
    std::string().swap(c.out_head);
    std::string().swap(c.out_body);   // a large response must not stay with an idle connection
    after_response(c);
}

void Server::after_response(Connection& c) {
    if (c.close_after_write) {
        if (!c.linger_after_write) return close_connection(c.fd);
        // The request was refused mid-way: the client may still be sending it. Read and drop it for
        // a little while, so that closing does not reset the connection before the answer is read.
        ::shutdown(c.fd, SHUT_WR);
        c.phase = Connection::Phase::lingering;
        c.deadline = Clock::now() + kLinger;
        return watch(c, EPOLLIN);
    }
    ++c.served;
    c.reader.emplace(limits_, router_.payload_max_length());
    c.in_body = false;
    c.phase = Connection::Phase::reading;
    c.deadline = Clock::now() + seconds(limits_.keep_alive_idle_s);
    if (c.pending.empty()) return watch(c, EPOLLIN);
    // Pipelined bytes wait for the loop's next turn rather than being taken here: a request
    // answered at once (refused at admission) would otherwise recurse once per pipelined
    // request. The socket is not read meanwhile, so they stay ahead of what arrives next.
    watch(c, 0);
    pipelined_.push_back({c.fd, c.id});
}

void Server::take_pipelined() {
    std::vector<std::pair<int, std::uint64_t>> ready;
    ready.swap(pipelined_);
    for (auto [fd, id] : ready) {
        auto it = connections_.find(fd);
        if (it == connections_.end() || it->second->id != id) continue;   // closed meanwhile
        Connection& c = *it->second;
        if (c.phase != Connection::Phase::reading) continue;
        std::string input = std::move(c.pending);
        c.pending.clear();
        watch(c, EPOLLIN);
        take_input(c, input.data(), input.size());
    }
}

void Server::discard_input(Connection& c) {
    for (int i = 0; i < kReadsPerEvent; ++i) {
        ssize_t n = ::recv(c.fd, read_buffer_.data(), read_buffer_.size(), 0);
        if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) return close_connection(c.fd);
        if (n < 0) return;
    }
}

void Server::sweep_deadlines() {
    const auto now = Clock::now();
    if (listening_paused_ && listen_fd_ >= 0) {
        epoll_event ev{};
        ev.events = EPOLLIN;
        ev.data.fd = listen_fd_;
        if (epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, listen_fd_, &ev) == 0) listening_paused_ = false;
    }
    std::vector<int> expired;
    for (auto& [fd, c] : connections_)
        if (c->phase != Connection::Phase::handling && now >= c->deadline) expired.push_back(fd);
    for (int fd : expired) {
        auto it = connections_.find(fd);
        if (it == connections_.end()) continue;
        Connection& c = *it->second;
        if (c.phase == Connection::Phase::reading && c.reader && c.reader->started()) {
            refuse(c, 408, "request",
                   c.in_body ? "the body was not complete within " + seconds_text(limits_.body_timeout_s) + " s"
                             : "the headers were not complete within " + seconds_text(limits_.header_timeout_s) + " s");
        } else {
            close_connection(fd);   // idle, a stalled reader of its response, or done lingering
        }
    }
}

}  // namespace granary::server::http
