// The connection layer (server/http/) against hostile clients on loopback: slow clients that
// never finish their headers, requests with huge header sections or bodies, and one client
// opening too many connections. Each must cost the server a bounded amount of time and memory
// and never starve /healthz or a worker's heartbeats.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <atomic>
#include <condition_variable>
#include <mutex>

#include "support/in_process_server.hpp"
#include "support/study_db.hpp"
#include "support/test_env.hpp"

namespace granary::testing {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A raw loopback TCP connection, for requests httplib::Client cannot send.
class RawConnection {
public:
    explicit RawConnection(int port) {
        fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_in addr{};
        addr.sin_family = AF_INET;
        addr.sin_port = htons(static_cast<std::uint16_t>(port));
        addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        timeval timeout{5, 0};
        setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
        if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
            ::close(fd_);
            fd_ = -1;
        }
    }
    ~RawConnection() {
        if (fd_ >= 0) ::close(fd_);
    }
    RawConnection(const RawConnection&) = delete;
    RawConnection& operator=(const RawConnection&) = delete;

    bool open() const { return fd_ >= 0; }
    bool send(const std::string& bytes) {
        std::size_t done = 0;
        while (done < bytes.size()) {
            ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
            if (n <= 0) return false;
            done += static_cast<std::size_t>(n);
        }
        return true;
    }
    // Something to read (a response, or the end of the connection) within timeout_s.
    bool readable(double timeout_s) const {
        pollfd p{fd_, POLLIN, 0};
        return ::poll(&p, 1, static_cast<int>(timeout_s * 1000)) == 1;
    }
    // Reads one response: the status (0 if none came within timeout_s) and the body.
    std::pair<int, std::string> response(double timeout_s = 5) {
        std::string in = std::move(buffered_);   // what came after the previous response
        buffered_.clear();
        auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
        std::size_t head_end = std::string::npos, length = 0;
        while (Clock::now() < until) {
            if (head_end == std::string::npos && (head_end = in.find("\r\n\r\n")) != std::string::npos) {
                auto at = in.find("Content-Length: ");
                length = at == std::string::npos ? 0 : std::stoul(in.substr(at + 16));
            }
            if (head_end != std::string::npos && in.size() >= head_end + 4 + length) break;
            if (!readable(std::chrono::duration<double>(until - Clock::now()).count())) break;
            char buf[65536];
            ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
            if (n <= 0) break;
            in.append(buf, static_cast<std::size_t>(n));
        }
        if (head_end == std::string::npos || in.compare(0, 9, "HTTP/1.1 ") != 0) return {0, in};
        if (in.size() > head_end + 4 + length) buffered_ = in.substr(head_end + 4 + length);
        return {std::stoi(in.substr(9, 3)), in.substr(head_end + 4, length)};
    }
    // Everything until the server closes the connection (bounded by timeout_s).
    std::string until_closed(double timeout_s) {
        std::string in = std::move(buffered_);
        buffered_.clear();
        auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
        while (Clock::now() < until && readable(std::chrono::duration<double>(until - Clock::now()).count())) {
            char buf[65536];
            ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
            if (n <= 0) break;
            in.append(buf, static_cast<std::size_t>(n));
        }
        return in;
    }
    // Sends chunks from next() until the server answers (or closes), at most max_bytes in
    // max_s; returns the bytes sent.
    std::size_t send_until_answered(const std::function<std::string()>& next, std::size_t max_bytes, double max_s) {
        std::size_t sent = 0;
        auto start = Clock::now();
        while (sent < max_bytes && seconds_since(start) < max_s && !readable(0)) {
            std::string chunk = next();
            if (!send(chunk)) break;
            sent += chunk.size();
        }
        return sent;
    }

private:
    int fd_ = -1;
    std::string buffered_;
};

// Peak resident memory of a process so far (VmHWM), in bytes.
std::size_t peak_rss_bytes(pid_t pid) {
    std::istringstream status(read_text("/proc/" + std::to_string(pid) + "/status"));
    std::string line;
    while (std::getline(status, line))
        if (line.rfind("VmHWM:", 0) == 0) return std::stoul(line.substr(6)) * 1024;
    throw std::runtime_error("no VmHWM for pid " + std::to_string(pid));
}

std::string config_file(const TempDir& dir, const json& settings) {
    std::string path = dir.file("config-" + server::random_hex(4) + ".json");
    write_text(path, settings.dump());
    return path;
}

std::string error_field(const std::string& body) {
    json j = json::parse(body, nullptr, false);
    return j.is_object() && j["error"].is_object() ? j["error"]["field"].get<std::string>() : "<no JSON error>";
}

constexpr std::size_t kMiB = 1 << 20;

// The answer to a request the server refused while it was still arriving: the status naming the
// field before max_sent bytes were sent (it stopped reading early), a peak RSS grown by under
// 10 MiB (it kept nothing of what it read), and the server still answering.
void expect_refused_while_read(ServerProcess& server, RawConnection& c, std::size_t peak_before, std::size_t sent,
                               const std::string& what_was_sent, int expected_status, const std::string& field,
                               std::size_t max_sent, const char* why_max_sent) {
    auto [status, body] = c.response();
    const std::size_t growth = peak_rss_bytes(server.process().pid()) - peak_before;
    std::printf("[ measured ] %s sent before the answer %d; peak RSS growth %zu KiB\n", what_was_sent.c_str(), status,
                growth >> 10);
    EXPECT_EQ(status, expected_status) << body;
    EXPECT_EQ(error_field(body), field) << body;
    EXPECT_LT(sent, max_sent) << why_max_sent;
    EXPECT_LT(growth, 10 * kMiB);
    EXPECT_EQ(loopback_client(server.port()).Get("/healthz")->status, 200);
}

TEST(ConnectionLayer, SixtyFourSlowClientsDelayNeitherHealthNorAWorkersLease) {
    TempDir dir;
    const std::string db = dir.file("slow.db");
    ServerProcess server(dir, db, {"--lease", "2"});
    auto submit = loopback_client(server.port(), ServerProcess::kToken)
                      .Post("/api/studies", small_study("slow", 1), "application/json");   // 4 jobs
    ASSERT_TRUE(submit);
    ASSERT_EQ(submit->status, 201) << submit->body;

    // 64 connections, each sending a few bytes of an unfinished header every 0.2 s; one that
    // the server closes (its header deadline) is opened again at once.
    std::atomic<bool> done{false};
    std::atomic<int> reconnects{0};
    std::thread drip([&] {
        std::vector<std::unique_ptr<RawConnection>> slow(64);
        auto fresh = [&](std::unique_ptr<RawConnection>& c) {
            c = std::make_unique<RawConnection>(server.port());
            c->send("GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n");
        };
        for (auto& c : slow) fresh(c);
        for (int round = 0; !done && round < 400; ++round) {   // 80 s at most
            for (auto& c : slow) {
                if (!c->open() || c->readable(0) || !c->send("X-Slow: a")) {
                    fresh(c);
                    ++reconnects;
                }
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(200));
        }
    });

    auto env = std::map<std::string, std::string>{{"GRANARY_FAKE_STEPS", "30"},
                                                  {"GRANARY_FAKE_STEP_S", "0.05"},   // 1.5 s a job, 4 jobs
                                                  {"GRANARY_FAKE_LOG", dir.file("fake.log")},
                                                  {"GRANARY_TOKEN", ServerProcess::kToken}};
    Child worker({fake_worker_binary(), "--server", server.url(), "--once", "--poll", "0.1", "--checkpoint-dir",
                  dir.file("ckpt")},
                 dir.file("worker.log"), env);
    int polls = 0, fast = 0;
    auto start = Clock::now();
    while ((polls < 20 || worker.running()) && polls < 200 && seconds_since(start) < 60) {
        httplib::Client health("127.0.0.1", server.port());
        health.set_connection_timeout(1, 0);
        health.set_read_timeout(1, 0);
        auto asked = Clock::now();
        auto res = health.Get("/healthz");
        ++polls;
        if (res && res->status == 200 && seconds_since(asked) < 1.0) ++fast;
        std::this_thread::sleep_for(std::chrono::milliseconds(150));
    }
    done = true;
    drip.join();
    auto code = worker.wait(30);
    ASSERT_TRUE(code) << worker.log();
    EXPECT_EQ(*code, 0) << worker.log();
    std::printf("[ measured ] /healthz answered within 1 s: %d of %d; slow connections reopened: %d\n", fast, polls,
                reconnects.load());
    EXPECT_GE(fast, polls * 95 / 100) << fast << " of " << polls << " health checks answered within 1 s";
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'done'"), 4) << worker.log();
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts WHERE state = 'lease_expired'"), 0) << server.process().log();
    EXPECT_EQ(db_count(db, "SELECT COUNT(*) FROM attempts"), 4);
}

TEST(ConnectionLayer, ThreeHundredThousandHeadersGet431WhileReadAndTheServerStaysSmall) {
    TempDir dir;
    ServerProcess server(dir, dir.file("headers.db"));
    ASSERT_EQ(loopback_client(server.port()).Get("/healthz")->status, 200);
    const std::size_t peak_before = peak_rss_bytes(server.process().pid());

    RawConnection c(server.port());
    ASSERT_TRUE(c.send("GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n"));
    int header = 0;
    const std::string filler(100, 'v');
    std::size_t sent = c.send_until_answered(
        [&] {
            std::string block;
            for (int i = 0; i < 500 && header < 300000; ++i, ++header)
                block += "X-Header-" + std::to_string(header) + ": " + filler + "\r\n";
            return block;
        },
        40 * kMiB, 20);
    expect_refused_while_read(server, c, peak_before, sent,
                              std::to_string(header) + " header lines (" + std::to_string(sent) + " bytes)", 431,
                              "headers", 8 * kMiB, "the server read far past its header limit before answering");
}

TEST(ConnectionLayer, AHundredMebibyteChunkedBodyGets413WhileReadAndIsNeverBuffered) {
    TempDir dir;
    ServerProcess server(dir, dir.file("chunked.db"),
                         {"--config", config_file(dir, {{"max_study_bytes", kMiB}, {"max_body_bytes", kMiB}})});
    ASSERT_EQ(loopback_client(server.port()).Get("/healthz")->status, 200);
    const std::size_t peak_before = peak_rss_bytes(server.process().pid());

    RawConnection c(server.port());
    ASSERT_TRUE(c.send(std::string("POST /api/worker/claim HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer ") +
                       ServerProcess::kToken + "\r\nTransfer-Encoding: chunked\r\n\r\n"));
    const std::string chunk = "10000\r\n" + std::string(0x10000, 'x') + "\r\n";   // 64 KiB of data
    std::size_t sent = c.send_until_answered([&] { return chunk; }, 100 * kMiB, 20);
    expect_refused_while_read(server, c, peak_before, sent, std::to_string(sent) + " chunked bytes", 413, "body",
                              50 * kMiB, "the answer came only after most of the body");
}

TEST(ConnectionLayer, AContentLengthOverTheLimitGets413BeforeAnyOfTheBodyIsSent) {
    TempDir dir;
    server::ApiConfig config = InProcessServer::default_config();
    config.max_body_bytes = kMiB;
    InProcessServer server(dir.file("length.db"), config);
    RawConnection c(server.port());
    ASSERT_TRUE(c.send(std::string("POST /api/worker/claim HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer ") +
                       InProcessServer::kToken + "\r\nContent-Length: 104857600\r\n\r\n"));
    auto asked = Clock::now();
    auto [status, body] = c.response(3);
    EXPECT_EQ(status, 413) << body;
    EXPECT_EQ(error_field(body), "body") << body;
    EXPECT_LT(seconds_since(asked), 1.0);
}

TEST(ConnectionLayer, OneClientGetsNoMoreThanItsConnectionsAndTheRestAre503) {
    TempDir dir;
    ServerProcess server(dir, dir.file("bound.db"),
                         {"--config", config_file(dir, {{"max_connections_per_client", 4}})});
    std::vector<std::unique_ptr<RawConnection>> held;
    for (int i = 0; i < 4; ++i) {
        held.push_back(std::make_unique<RawConnection>(server.port()));
        ASSERT_TRUE(held.back()->send("GET /healthz HTTP/1.1\r\n"));   // accepted, unfinished
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));   // the server has accepted all four
    RawConnection fifth(server.port());
    auto [status, body] = fifth.response(3);
    EXPECT_EQ(status, 503) << body;
    EXPECT_EQ(error_field(body), "connections") << body;
    for (auto& c : held) EXPECT_FALSE(c->readable(0)) << "a held connection was closed";

    held.pop_back();   // one slot free again
    ASSERT_TRUE(wait_until(
        [&] {
            auto res = loopback_client(server.port()).Get("/healthz");
            return res && res->status == 200;
        },
        3));
}

TEST(ConnectionLayer, HeadersNotCompleteWithinTheirDeadlineGet408) {
    TempDir dir;
    ServerProcess server(dir, dir.file("deadline.db"), {"--config", config_file(dir, {{"header_timeout_s", 1}})});
    RawConnection c(server.port());
    ASSERT_TRUE(c.send("GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n"));
    auto asked = Clock::now();
    bool still_sending = true;
    for (int i = 0; i < 30 && still_sending && !c.readable(0.1); ++i) still_sending = c.send("X-Slow: a");
    auto [status, body] = c.response(3);
    EXPECT_EQ(status, 408) << body;
    EXPECT_EQ(error_field(body), "request") << body;
    EXPECT_GT(seconds_since(asked), 0.8);
    EXPECT_LT(seconds_since(asked), 2.5);
}

TEST(ConnectionLayer, KeepAlivePipeliningHeadAndABodilessPost) {
    TempDir dir;
    InProcessServer server(dir.file("wire.db"));
    auto submit = server.writer().Post("/api/studies", small_study("wire", 1), "application/json");
    ASSERT_EQ(submit->status, 201);
    RawConnection c(server.port());
    // Two requests in one write: both answered, in order, on the one connection.
    ASSERT_TRUE(c.send("GET /healthz HTTP/1.1\r\nHost: a\r\n\r\nGET /api/studies/1 HTTP/1.1\r\nHost: a\r\n\r\n"));
    auto [first, health] = c.response();
    EXPECT_EQ(first, 200);
    EXPECT_EQ(json::parse(health)["status"], "ok");
    auto [second, study] = c.response();
    EXPECT_EQ(second, 200);
    EXPECT_EQ(json::parse(study)["name"], "wire");
    // A POST with neither Content-Length nor Transfer-Encoding has an empty body.
    ASSERT_TRUE(c.send(std::string("POST /api/jobs/1/cancel HTTP/1.1\r\nHost: a\r\nAuthorization: Bearer ") +
                       InProcessServer::kToken + "\r\n\r\n"));
    auto [cancelled, job] = c.response();
    EXPECT_EQ(cancelled, 200) << job;
    EXPECT_EQ(json::parse(job)["state"], "cancelled") << job;
    // HEAD: the headers of the GET, no body; then the connection closes as asked.
    ASSERT_TRUE(c.send("HEAD /healthz HTTP/1.1\r\nHost: a\r\nConnection: close\r\n\r\n"));
    std::string raw = c.until_closed(3);
    EXPECT_EQ(raw.rfind("HTTP/1.1 200 ", 0), 0u) << raw;
    EXPECT_NE(raw.find("Content-Length: "), std::string::npos) << raw;
    ASSERT_GE(raw.size(), 4u);
    EXPECT_EQ(raw.substr(raw.size() - 4), "\r\n\r\n") << "HEAD got a body: " << raw;
}

TEST(ConnectionLayer, MalformedFramingGets400And405NamesTheMethods) {
    TempDir dir;
    InProcessServer server(dir.file("framing.db"));
    const std::string auth = std::string("Authorization: Bearer ") + InProcessServer::kToken + "\r\n";
    struct Case {
        std::string request;
        int status;
        std::string field;
    };
    std::vector<Case> cases{
        {"POST /api/worker/claim HTTP/1.1\r\n" + auth + "Content-Length: 2\r\nTransfer-Encoding: chunked\r\n\r\n{}",
         400, "Transfer-Encoding"},
        {"POST /api/worker/claim HTTP/1.1\r\n" + auth + "Content-Length: 2\r\nContent-Length: 3\r\n\r\n{}", 400,
         "Content-Length"},
        {"POST /api/worker/claim HTTP/1.1\r\n" + auth + "Content-Length: -1\r\n\r\n", 400, "Content-Length"},
        {"POST /api/worker/claim HTTP/1.1\r\n" + auth + "Transfer-Encoding: chunked\r\n\r\nzz\r\n", 400, "body"},
        {"POST /api/worker/claim HTTP/1.1\r\n" + auth + "Transfer-Encoding: gzip\r\n\r\n", 501, "Transfer-Encoding"},
        {"GET /healthz HTTP/2.0\r\n\r\n", 505, "version"},
        {"GET healthz HTTP/1.1\r\n\r\n", 400, "target"},
        {"GET /healthz HTTP/1.1\r\nX-Folded: a\r\n b\r\n\r\n", 400, "headers"},
        {"GET /healthz HTTP/1.1\r\nNo colon here\r\n\r\n", 400, "headers"},
        {"GET /" + std::string(9000, 'a') + " HTTP/1.1\r\n\r\n", 414, "request line"},
        {"GET /api/worker/claim HTTP/1.1\r\n" + auth + "\r\n", 405, "method"},
    };
    for (const auto& k : cases) {
        SCOPED_TRACE(k.request.substr(0, 80));
        RawConnection c(server.port());
        ASSERT_TRUE(c.send(k.request));
        auto [status, body] = c.response(3);
        EXPECT_EQ(status, k.status) << body;
        EXPECT_EQ(error_field(body), k.field) << body;
    }
    EXPECT_EQ(server.reader().Get("/healthz")->status, 200);
}

TEST(ConnectionLayer, WorkerRoutesAnswerWhileEveryUserThreadIsBusyAndAFullQueueGets503) {
    server::http::Router router;
    std::mutex mutex;
    std::condition_variable released;
    bool release = false;
    std::atomic<int> inside{0};
    router.Get("/slow", [&](const httplib::Request&, httplib::Response& res) {
        ++inside;
        std::unique_lock lock(mutex);
        released.wait_for(lock, std::chrono::seconds(10), [&] { return release; });
        res.set_content("slow", "text/plain");
    });
    router.Post("/api/worker/heartbeat",
                [](const httplib::Request&, httplib::Response& res) { res.set_content("beat", "text/plain"); });
    router.set_refusal_handler([](const httplib::Request&, httplib::Response& res, const std::string& field,
                                  const std::string&) { res.set_content(field, "text/plain"); });
    server::http::Limits limits;
    limits.user_threads = 2;
    limits.worker_threads = 1;
    limits.max_queued_requests = 1;
    server::http::Server http(router, limits);
    const int port = http.bind("127.0.0.1", 0);
    std::thread serve([&] { http.run(); });
    struct Stop {   // also when an assertion returns early
        std::function<void()> f;
        ~Stop() { f(); }
    } stop{[&] {
        {
            std::lock_guard lock(mutex);
            release = true;
        }
        released.notify_all();
        http.stop();
        serve.join();
    }};

    // Two requests hold both user threads, a third waits in the queue, a fourth is refused.
    std::vector<std::unique_ptr<RawConnection>> slow;
    for (int i = 0; i < 3; ++i) {
        slow.push_back(std::make_unique<RawConnection>(port));
        ASSERT_TRUE(slow.back()->send("GET /slow HTTP/1.1\r\nHost: a\r\n\r\n"));
    }
    ASSERT_TRUE(wait_until([&] { return inside == 2; }, 5)) << inside;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));   // the third is read and queued
    RawConnection refused(port);
    ASSERT_TRUE(refused.send("GET /slow HTTP/1.1\r\nHost: a\r\n\r\n"));
    auto [busy, field] = refused.response(3);
    EXPECT_EQ(busy, 503);
    EXPECT_EQ(field, "server");

    RawConnection worker(port);
    auto asked = Clock::now();
    ASSERT_TRUE(worker.send("POST /api/worker/heartbeat HTTP/1.1\r\nHost: a\r\nContent-Length: 0\r\n\r\n"));
    auto [beat, body] = worker.response(3);
    EXPECT_EQ(beat, 200);
    EXPECT_EQ(body, "beat");
    EXPECT_LT(seconds_since(asked), 1.0);

    {
        std::lock_guard lock(mutex);
        release = true;
    }
    released.notify_all();
    for (auto& c : slow) EXPECT_EQ(c->response(5), std::make_pair(200, std::string("slow")));
}

TEST(ConnectionLayer, AClientThatDoesNotReadItsResponseIsCutOffAtTheWriteDeadline) {
    server::http::Router router;
    const std::size_t big = 64 * kMiB;
    router.Get("/big", [&](const httplib::Request&, httplib::Response& res) {
        res.set_content(std::string(big, 'b'), "text/plain");
    });
    server::http::Limits limits;
    limits.write_timeout_s = 1;
    server::http::Server http(router, limits);
    const int port = http.bind("127.0.0.1", 0);
    std::thread serve([&] { http.run(); });
    RawConnection c(port);
    ASSERT_TRUE(c.send("GET /big HTTP/1.1\r\nHost: a\r\n\r\n"));
    std::this_thread::sleep_for(std::chrono::milliseconds(2500));   // reading nothing, past the deadline
    std::size_t received = c.until_closed(10).size();
    http.stop();
    serve.join();
    EXPECT_GT(received, 0u);
    EXPECT_LT(received, big) << "the whole response was written: no write deadline";
}

TEST(ConnectionLayer, StoppingLetsARunningHandlerAnswer) {
    server::http::Router router;
    std::atomic<bool> started{false};
    router.Post("/api/worker/complete", [&](const httplib::Request&, httplib::Response& res) {
        started = true;
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        res.set_content("stored", "text/plain");
    });
    server::http::Server http(router, {});
    const int port = http.bind("127.0.0.1", 0);
    std::thread serve([&] { http.run(); });
    RawConnection c(port);
    ASSERT_TRUE(c.send("POST /api/worker/complete HTTP/1.1\r\nHost: a\r\nContent-Length: 0\r\n\r\n"));
    bool running = wait_until([&] { return started.load(); }, 5);
    http.stop();
    serve.join();
    ASSERT_TRUE(running);
    EXPECT_EQ(c.response(3), std::make_pair(200, std::string("stored")));
}

TEST(ConnectionLayer, AConnectionClosesAfterItsKeepAliveRequests) {
    TempDir dir;
    server::http::Limits limits;
    limits.max_keep_alive_requests = 2;
    InProcessServer server(dir.file("keepalive.db"), InProcessServer::default_config(), limits);
    RawConnection c(server.port());
    ASSERT_TRUE(c.send("GET /healthz HTTP/1.1\r\nHost: a\r\n\r\n"));
    EXPECT_EQ(c.response().first, 200);
    ASSERT_TRUE(c.send("GET /healthz HTTP/1.1\r\nHost: a\r\n\r\n"));
    std::string last = c.until_closed(3);
    EXPECT_EQ(last.rfind("HTTP/1.1 200 ", 0), 0u) << last;
    EXPECT_NE(last.find("Connection: close\r\n"), std::string::npos) << last;
}

}  // namespace
}  // namespace granary::testing
