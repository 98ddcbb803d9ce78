#pragma once
// Shared helpers of the server tests: scratch directories, the built binaries, child
// processes with deadlines, loopback HTTP, polling with a bound, and a small valid study.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "common/digest.hpp"

extern char** environ;

namespace granary::testing {

namespace fs = std::filesystem;
using nlohmann::json;

// A fresh directory, removed afterwards unless GRANARY_KEEP_TEST_DIRS is set.
class TempDir {
public:
    TempDir() {
        path_ = fs::temp_directory_path() / ("granary-test-" + server::random_hex(6));
        fs::create_directories(path_);
    }
    ~TempDir() {
        if (!std::getenv("GRANARY_KEEP_TEST_DIRS")) {
            std::error_code ec;
            fs::remove_all(path_, ec);
        }
    }
    const fs::path& path() const { return path_; }
    std::string file(const std::string& name) const { return (path_ / name).string(); }

private:
    fs::path path_;
};

inline std::string binary(const std::string& relative) {
    std::string path = std::string(GRANARY_BINARY_DIR) + "/" + relative;
    if (!fs::exists(path)) throw std::runtime_error("test binary missing (build it first): " + path);
    return path;
}
inline std::string server_binary() { return binary("server/granary-server"); }
inline std::string worker_binary() { return binary("server/granary-worker"); }
inline std::string fake_worker_binary() { return binary("tests/granary-worker-fake"); }
inline std::string client_binary() { return binary("client/granary"); }

// Polls until pred() holds; false after the timeout. Every wait in these tests is bounded.
inline bool wait_until(const std::function<bool()>& pred, double timeout_s, double poll_s = 0.02) {
    auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < until) {
        if (pred()) return true;
        std::this_thread::sleep_for(std::chrono::duration<double>(poll_s));
    }
    return pred();
}

inline std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

inline void write_text(const std::string& path, const std::string& text) {
    std::ofstream out(path);
    out << text;
}

// A child process with its output in a log file; killed (SIGKILL) if still alive at the end.
class Child {
public:
    Child(const std::vector<std::string>& argv, const std::string& log_path,
          const std::map<std::string, std::string>& extra_env = {}, const std::string& cwd = "")
        : log_path_(log_path) {
        std::vector<std::string> env_strings;
        for (char** e = environ; *e; ++e) {
            std::string kv = *e;
            if (!extra_env.count(kv.substr(0, kv.find('=')))) env_strings.push_back(kv);
        }
        for (const auto& [k, v] : extra_env) env_strings.push_back(k + "=" + v);
        std::vector<char*> args, envp;
        for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
        args.push_back(nullptr);
        for (auto& e : env_strings) envp.push_back(e.data());
        envp.push_back(nullptr);

        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
        posix_spawn_file_actions_adddup2(&actions, 1, 2);
        posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
        if (!cwd.empty()) posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
        posix_spawnattr_t attr;
        posix_spawnattr_init(&attr);
        sigset_t none;
        sigemptyset(&none);
        posix_spawnattr_setsigmask(&attr, &none);   // test threads may block signals; children must not
        posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
        int rc = posix_spawn(&pid_, args[0], &actions, &attr, args.data(), envp.data());
        posix_spawn_file_actions_destroy(&actions);
        posix_spawnattr_destroy(&attr);
        if (rc != 0) throw std::runtime_error("cannot start " + argv[0]);
    }
    ~Child() {
        if (running()) {
            ::kill(pid_, SIGKILL);
            wait(10);
        }
    }
    Child(const Child&) = delete;
    Child& operator=(const Child&) = delete;

    pid_t pid() const { return pid_; }
    void signal(int sig) const {
        if (!status_) ::kill(pid_, sig);   // never a reaped pid: it may belong to someone else now
    }
    bool running() {
        if (status_) return false;
        int st = 0;
        if (waitpid(pid_, &st, WNOHANG) == pid_) status_ = st;
        return !status_;
    }
    // The exit code (or 128 + signal) once the child has ended; nullopt after the timeout.
    std::optional<int> wait(double timeout_s) {
        wait_until([&] { return !running(); }, timeout_s, 0.01);
        if (!status_) return std::nullopt;
        if (WIFEXITED(*status_)) return WEXITSTATUS(*status_);
        return 128 + WTERMSIG(*status_);
    }
    std::string log() const { return read_text(log_path_); }

private:
    pid_t pid_ = -1;
    std::string log_path_;
    std::optional<int> status_;
};

// Runs a command to completion (bounded) and returns its exit code and output.
struct CommandResult {
    int code = -1;
    std::string output;
};
inline CommandResult run_command(const std::vector<std::string>& argv, const std::string& log_path,
                                 double timeout_s, const std::map<std::string, std::string>& env = {},
                                 const std::string& cwd = "") {
    Child child(argv, log_path, env, cwd);
    auto code = child.wait(timeout_s);
    return {code.value_or(-1), child.log()};
}

// A granary-server process on a free loopback port.
class ServerProcess {
public:
    static constexpr const char* kToken = "test-token-123";

    ServerProcess(const TempDir& dir, const std::string& db, std::vector<std::string> extra = {}, int port = 0)
        : dir_(dir), db_(db), extra_(std::move(extra)) {
        start(port);
    }
    void start(int port) {
        std::string port_file = dir_.file("port-" + server::random_hex(4));
        std::vector<std::string> argv{server_binary(), "--db", db_, "--port", std::to_string(port), "--port-file",
                                      port_file};
        argv.insert(argv.end(), extra_.begin(), extra_.end());
        child_ = std::make_unique<Child>(argv, dir_.file("server.log"),
                                         std::map<std::string, std::string>{{"GRANARY_TOKEN", kToken}});
        if (!wait_until([&] { return fs::exists(port_file) || !child_->running(); }, 20))
            throw std::runtime_error("granary-server did not start:\n" + child_->log());
        if (!child_->running()) throw std::runtime_error("granary-server exited:\n" + child_->log());
        port_ = std::stoi(read_text(port_file));
    }
    void stop() {
        child_->signal(SIGTERM);
        if (!child_->wait(20)) child_->signal(SIGKILL);
        child_->wait(10);
    }
    void restart() {
        int port = port_;
        stop();
        start(port);   // same port: workers keep their URL
    }
    int port() const { return port_; }
    std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
    Child& process() { return *child_; }

private:
    const TempDir& dir_;
    std::string db_;
    std::vector<std::string> extra_;
    std::unique_ptr<Child> child_;
    int port_ = 0;
};

// Loopback HTTP with short timeouts.
inline httplib::Client loopback_client(int port, const std::string& token = "") {
    httplib::Client client("127.0.0.1", port);
    client.set_connection_timeout(5, 0);
    client.set_read_timeout(30, 0);
    client.set_write_timeout(30, 0);
    if (!token.empty()) client.set_bearer_token_auth(token.c_str());
    return client;
}

inline json body_json(const httplib::Result& res) {
    if (!res) throw std::runtime_error("no HTTP response: " + httplib::to_string(res.error()));
    return json::parse(res->body);
}

// A valid study in the real format (schema/study-format.md): a 2 x 2 matrix, 2 replicates.
inline json small_study_json(const std::string& name = "small", int replicates = 2) {
    return {{"format_version", 1},
            {"name", name},
            {"particles", {{"fill_mass_kg", 2.28}}},
            {"matrix", {{"diameter_ratio", {2.16, 3}}, {"fines_fraction", {0.1, 0.3}}}},
            {"run", {{"scale", 0.02}, {"scale_geometry", true}, {"seed", 1}, {"replicates", replicates}, {"threads", 2}}}};
}
inline std::string small_study(const std::string& name = "small", int replicates = 2) {
    return small_study_json(name, replicates).dump();
}

}  // namespace granary::testing
