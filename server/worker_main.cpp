// granary-worker: runs silo jobs from a database file or a granary-server.
#include "command_line.hpp"
#include "silo/silo_run.hpp"
#include "process/worker_cli.hpp"

int main(int argc, char** argv) {
    using namespace granary;
    return server::run_worker_cli("granary-worker", cli::to_args(argc, argv),
                                  [](const silo::SiloCase& c, const silo::RunHooks& hooks) {
                                      return silo::run_silo_case(c, hooks);
                                  });
}
