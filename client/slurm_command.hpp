#pragma once
// granary slurm submit: the workers of a study as a Slurm job array (scripts/slurm/
// granary-workers.sbatch, carried in the binary), each task one `granary-worker --server URL
// --once --study ID`. The token reaches the job through the environment (sbatch --export),
// never through a command line.
#include <string>
#include <vector>

#include "command_line.hpp"

namespace granary::client {

struct SlurmSubmitLine {
    long long study_id = 0;
    int workers = 4;                  // array tasks
    std::string partition;            // empty: the cluster's default
    std::string time_limit;           // sbatch --time, empty: the partition's default
    int cpus_per_task = 2;
    std::string server, token;        // default $GRANARY_SERVER, $GRANARY_TOKEN
    std::string worker_program;       // default: granary-worker beside this granary, else on PATH
    std::string output = "granary-worker-%A_%a.log";
    std::string sbatch = "sbatch";
    double checkpoint_every_s = 300;
    bool print_only = false;          // print the sbatch command and script, submit nothing
};

void add_slurm_submit_options(CLI::App& command, SlurmSubmitLine& line);

// The sbatch arguments (without the program) for a submission: the array, the limits and the
// names of the variables exported to the job.
std::vector<std::string> sbatch_arguments(const SlurmSubmitLine& line);

// Checks the study on the server, then submits; prints the Slurm job id. Returns the exit code.
int slurm_submit(SlurmSubmitLine line);

}  // namespace granary::client
