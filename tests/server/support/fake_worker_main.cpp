// granary-worker-fake (tests only): the real worker command line with FakeRunner instead of
// the engine. GRANARY_FAKE_STEPS, GRANARY_FAKE_STEP_S and GRANARY_FAKE_LOG configure it.
#include <cstdlib>
#include <string>

#include "command_line.hpp"
#include "support/fake_runner.hpp"
#include "process/worker_cli.hpp"

int main(int argc, char** argv) {
    using namespace granary;
    testing::FakeRunnerOptions options;
    if (auto v = cli::env("GRANARY_FAKE_STEPS")) options.steps = std::stoi(*v);
    if (auto v = cli::env("GRANARY_FAKE_STEP_S")) options.step_s = std::stod(*v);
    if (auto v = cli::env("GRANARY_FAKE_LOG")) options.log_path = *v;
    return server::run_worker_cli("granary-worker-fake", cli::to_args(argc, argv), testing::FakeRunner(options));
}
