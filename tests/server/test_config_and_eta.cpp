// granary-server settings (flags, config file, environment) and the study ETA estimate.
#include <gtest/gtest.h>

#include <cstdlib>

#include "command_line.hpp"
#include "catalog/eta.hpp"
#include "process/server_config.hpp"
#include "support/test_env.hpp"

namespace granary::server {
namespace {

TEST(ServerConfig, DefaultsBindLoopbackAndGenerateATokenWhenNoneIsGiven) {
    unsetenv("GRANARY_TOKEN");
    ServerConfig c = load_server_config({});
    EXPECT_EQ(c.host, "127.0.0.1");
    EXPECT_EQ(c.port, 8080);
    EXPECT_TRUE(c.token_generated);
    EXPECT_EQ(c.api.token.size(), 32u);
}

TEST(ServerConfig, FileThenEnvironmentThenFlags) {
    testing::TempDir dir;
    testing::write_text(dir.file("c.json"), R"({"db": "from-file.db", "port": 9000, "token": "file-token-1",
                                               "lease_s": 12, "max_failures": 5, "max_study_bytes": 4096})");
    setenv("GRANARY_TOKEN", "env-token-12", 1);
    ServerConfig c = load_server_config({"--config", dir.file("c.json"), "--port", "9100"});
    unsetenv("GRANARY_TOKEN");
    EXPECT_EQ(c.db_path, "from-file.db");
    EXPECT_EQ(c.port, 9100);
    EXPECT_EQ(c.api.token, "env-token-12");
    EXPECT_FALSE(c.token_generated);
    EXPECT_EQ(c.api.queue.lease_s, 12);
    EXPECT_EQ(c.api.queue.max_failures, 5);
    EXPECT_EQ(c.api.max_study_bytes, 4096u);
}

TEST(ServerConfig, MistakesNameTheirSetting) {
    testing::TempDir dir;
    testing::write_text(dir.file("c.json"), R"({"prot": 9000})");
    auto message = [](const std::vector<std::string>& args) {
        try {
            load_server_config(args);
        } catch (const cli::UsageError& e) {
            return std::string(e.what());
        }
        return std::string("accepted");
    };
    EXPECT_NE(message({"--config", dir.file("c.json")}).find("/prot: unknown field"), std::string::npos);
    EXPECT_NE(message({"--port", "70000"}).find("--port"), std::string::npos);
    EXPECT_NE(message({"--lease", "soon"}).find("--lease"), std::string::npos);
    EXPECT_NE(message({"--colour", "red"}).find("unknown option --colour"), std::string::npos);
    EXPECT_NE(message({"--token", "short"}).find("at least 8"), std::string::npos);
    EXPECT_NE(message({"--config", dir.file("missing.json")}).find("cannot read"), std::string::npos);
    EXPECT_EQ(message({"--lease", "0.5"}), "--lease: must be a number from 1 to 86400, not '0.5'");
    EXPECT_EQ(message({"--threads", "0"}), "--threads: must be an integer from 1 to 256, not '0'");
    EXPECT_EQ(message({"stray"}), "unexpected argument 'stray'");
}

TEST(ServerConfig, HelpAndVersionAreAnsweredNotRun) {
    for (const char* flag : {"-h", "--help", "--version"})
        EXPECT_THROW(load_server_config({flag}), cli::InfoRequested) << flag;
    try {
        load_server_config({"--help"});
    } catch (const cli::InfoRequested& help) {
        EXPECT_NE(std::string(help.what()).find("--max-failures N"), std::string::npos) << help.what();
        EXPECT_NE(std::string(help.what()).find("(1 to 86400; default 30)"), std::string::npos) << help.what();
    }
}

TEST(ServerConfig, ConnectionLimitsComeFromTheFileAndAreChecked) {
    unsetenv("GRANARY_TOKEN");
    testing::TempDir dir;
    testing::write_text(dir.file("c.json"), R"({"header_timeout_s": 2.5, "body_timeout_s": 30, "max_header_bytes": 4096,
                                               "max_header_count": 20, "max_connections": 50,
                                               "max_connections_per_client": 5, "worker_threads": 2})");
    ServerConfig c = load_server_config({"--config", dir.file("c.json")});
    EXPECT_EQ(c.http.header_timeout_s, 2.5);
    EXPECT_EQ(c.http.body_timeout_s, 30);
    EXPECT_EQ(c.http.max_header_bytes, 4096u);
    EXPECT_EQ(c.http.max_header_count, 20u);
    EXPECT_EQ(c.http.max_connections, 50);
    EXPECT_EQ(c.http.max_connections_per_client, 5);
    EXPECT_EQ(c.http.worker_threads, 2);
    auto refusal = [&](const std::string& settings) {
        testing::write_text(dir.file("bad.json"), settings);
        try {
            load_server_config({"--config", dir.file("bad.json")});
        } catch (const cli::UsageError& e) {
            return std::string(e.what());
        }
        return std::string("accepted");
    };
    EXPECT_NE(refusal(R"({"header_timeout_s": 0})").find("header_timeout_s"), std::string::npos);
    EXPECT_NE(refusal(R"({"max_header_bytes": -1})").find("max_header_bytes"), std::string::npos);
    EXPECT_NE(refusal(R"({"max_connections": 4, "max_connections_per_client": 5})").find("max_connections_per_client"),
              std::string::npos);
    EXPECT_NE(refusal(R"({"worker_threads": 0})").find("worker_threads"), std::string::npos);
    EXPECT_NE(refusal(R"({"body_timeout_s": "long"})").find("body_timeout_s"), std::string::npos);
}

TEST(Eta, FromRunningJobsAndTheMeanDurationOfFinishedOnes) {
    EXPECT_EQ(estimate_eta_s({}, 0, std::nullopt, 0), 0.0);
    EXPECT_FALSE(estimate_eta_s({}, 3, std::nullopt, 0));   // nothing to go on yet
    // Two running jobs reporting their own ETA, four queued at 100 s each, two workers.
    EXPECT_DOUBLE_EQ(*estimate_eta_s({{0.5, 10.0, 50}, {0.2, 30.0, 20}}, 4, 100.0, 2), (10 + 30 + 400) / 2.0);
    // No finished job: a running job's pace stands in for the duration (20 s at 25 % -> 80 s).
    EXPECT_DOUBLE_EQ(*estimate_eta_s({{0.25, std::nullopt, 20}}, 1, std::nullopt, 1), 60 + 80);
}

}  // namespace
}  // namespace granary::server
