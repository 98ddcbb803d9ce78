// granary slurm submit without a cluster: the sbatch it runs is a stand-in that records its
// command line, the token's presence in its environment and the script on its stdin. The real
// cluster is tests/slurm/slurm_cluster_test.py.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include "support/test_env.hpp"

namespace granary::testing {
namespace {

TEST(SlurmSubmit, HandsTheTokenToSbatchInItsEnvironmentOnlyAndPrintsTheSlurmJobId) {
    TempDir dir;
    ServerProcess srv(dir, dir.file("q.db"));
    auto w = loopback_client(srv.port(), ServerProcess::kToken);
    ASSERT_EQ(w.Post("/api/studies", small_study("slurm", 1), "application/json")->status, 201);
    const std::string sbatch = dir.file("sbatch");
    write_text(sbatch, "#!/bin/sh\n"
                       "printf '%s\\n' \"$@\" > \"$(dirname \"$0\")/argv\"\n"
                       "[ \"$GRANARY_TOKEN\" = \"" + std::string(ServerProcess::kToken) + "\" ] && echo yes > \"$(dirname \"$0\")/token\"\n"
                       "cat > \"$(dirname \"$0\")/script\"\n"
                       "echo '4242;granary'\n");
    chmod(sbatch.c_str(), 0755);
    const std::map<std::string, std::string> env{{"GRANARY_TOKEN", ServerProcess::kToken}};
    auto out = run_command({client_binary(), "slurm", "submit", "1", "--workers", "3", "--time", "1:30:00",
                            "--partition", "short,long", "--cpus-per-task", "4", "--server", srv.url(), "--sbatch",
                            sbatch, "--worker", "/opt/granary/bin/granary-worker"},
                           dir.file("submit.log"), 60, env);
    ASSERT_EQ(out.code, 0) << out.output;
    EXPECT_NE(out.output.find("Slurm job 4242: 3 workers"), std::string::npos) << out.output;
    const std::string argv = read_text(dir.file("argv"));
    EXPECT_EQ(argv.find(ServerProcess::kToken), std::string::npos) << "the token is on sbatch's command line";
    for (const char* arg : {"--array=1-3\n", "--time=1:30:00\n", "--partition=short,long\n", "--cpus-per-task=4\n",
                            "--parsable\n", "--export=ALL,GRANARY_SERVER,GRANARY_TOKEN,GRANARY_STUDY_ID,GRANARY_WORKER"})
        EXPECT_NE(argv.find(arg), std::string::npos) << arg << " not in:\n" << argv;
    EXPECT_EQ(read_text(dir.file("token")), "yes\n");
    const std::string script = read_text(dir.file("script"));
    EXPECT_EQ(script, read_text(std::string(GRANARY_SOURCE_DIR) + "/scripts/slurm/granary-workers.sbatch"));
    EXPECT_NE(script.find("exec \"${GRANARY_WORKER:-granary-worker}\" --server \"$GRANARY_SERVER\" --once"),
              std::string::npos);

    // Refused before anything is submitted: no such study, a limit that is not a Slurm time, no token.
    fs::remove(dir.file("argv"));
    auto missing = run_command({client_binary(), "slurm", "submit", "99", "--server", srv.url(), "--sbatch", sbatch},
                               dir.file("missing.log"), 60, env);
    EXPECT_EQ(missing.code, 4) << missing.output;
    auto bad_time = run_command({client_binary(), "slurm", "submit", "1", "--time", "1h; rm -rf ~", "--sbatch", sbatch},
                                dir.file("time.log"), 60, env);
    EXPECT_EQ(bad_time.code, 2) << bad_time.output;
    EXPECT_NE(bad_time.output.find("--time"), std::string::npos) << bad_time.output;
    auto no_token = run_command({client_binary(), "slurm", "submit", "1", "--server", srv.url(), "--sbatch", sbatch},
                                dir.file("token.log"), 60, {{"GRANARY_TOKEN", ""}});
    EXPECT_EQ(no_token.code, 2) << no_token.output;
    EXPECT_FALSE(fs::exists(dir.file("argv")));
    auto failing = run_command({client_binary(), "slurm", "submit", "1", "--server", srv.url(), "--sbatch", "/bin/false"},
                               dir.file("false.log"), 60, env);
    EXPECT_EQ(failing.code, 1) << failing.output;
    EXPECT_NE(failing.output.find("failed"), std::string::npos) << failing.output;
}

}  // namespace
}  // namespace granary::testing
