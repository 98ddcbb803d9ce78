#pragma once
// What a worker says about the machine it runs on (stored with each attempt): its Slurm job and
// array ids, the CPUs and the memory it may use. The environment is data: a value that is not a
// plain decimal number within its bounds is left out, never passed on.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "store/queue.hpp"

namespace granary::server {

using EnvironmentLookup = std::function<std::optional<std::string>(const char* name)>;

// From the environment (SLURM_JOB_ID, SLURM_ARRAY_JOB_ID, SLURM_ARRAY_TASK_ID, SLURM_CPUS_PER_TASK,
// SLURM_MEM_PER_NODE, SLURM_MEM_PER_CPU in MiB), else this process's CPU affinity and the
// machine's physical memory. `note` hears one line per value that was ignored.
WorkerHost worker_host(const EnvironmentLookup& env, const std::function<void(const std::string&)>& note = {});
WorkerHost worker_host_from_environment(const std::function<void(const std::string&)>& note = {});

// "123" -> 123 within [low, high]; anything else (signs, spaces, "12abc", overflow) -> nullopt.
std::optional<std::int64_t> parse_bounded_decimal(const std::string& text, std::int64_t low, std::int64_t high);

}  // namespace granary::server
