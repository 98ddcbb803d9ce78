#include "jobs/worker_host.hpp"

#include <sched.h>
#include <unistd.h>

#include <cstdlib>

namespace granary::server {

std::optional<std::int64_t> parse_bounded_decimal(const std::string& text, std::int64_t low, std::int64_t high) {
    if (text.empty() || text.size() > 19) return std::nullopt;
    std::int64_t value = 0;
    for (char c : text) {
        if (c < '0' || c > '9') return std::nullopt;
        value = value * 10 + (c - '0');   // at most 19 digits: no overflow
    }
    if (value < low || value > high) return std::nullopt;
    return value;
}

WorkerHost worker_host(const EnvironmentLookup& env, const std::function<void(const std::string&)>& note) {
    auto read = [&](const char* name, std::int64_t low, std::int64_t high) -> std::optional<std::int64_t> {
        std::optional<std::string> text = env(name);
        if (!text) return std::nullopt;
        std::optional<std::int64_t> v = parse_bounded_decimal(*text, low, high);
        if (!v && note)
            note(std::string(name) + " ignored: not a whole number from " + std::to_string(low) + " to " +
                 std::to_string(high) + " (" + std::to_string(text->size()) + " characters)");
        return v;
    };
    WorkerHost h;
    h.slurm_job_id = read("SLURM_JOB_ID", 1, kMaxSlurmId);
    h.slurm_array_job_id = read("SLURM_ARRAY_JOB_ID", 1, kMaxSlurmId);
    h.slurm_array_task_id = read("SLURM_ARRAY_TASK_ID", 0, kMaxSlurmId);
    h.cpus = read("SLURM_CPUS_PER_TASK", 1, kMaxWorkerCpus);
    if (!h.cpus) {
        cpu_set_t set;
        CPU_ZERO(&set);
        if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) h.cpus = CPU_COUNT(&set);
    }
    constexpr std::int64_t kMiB = 1 << 20;
    const std::int64_t max_mib = kMaxWorkerMemoryBytes / kMiB;
    if (auto per_node = read("SLURM_MEM_PER_NODE", 1, max_mib)) {
        h.memory_bytes = *per_node * kMiB;
    } else if (auto per_cpu = read("SLURM_MEM_PER_CPU", 1, max_mib)) {
        const std::int64_t cpus = h.cpus.value_or(1);
        if (*per_cpu <= max_mib / cpus) h.memory_bytes = *per_cpu * cpus * kMiB;
    } else {
        const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
        if (pages > 0 && page > 0 && pages <= kMaxWorkerMemoryBytes / page)
            h.memory_bytes = static_cast<std::int64_t>(pages) * page;
    }
    return h;
}

WorkerHost worker_host_from_environment(const std::function<void(const std::string&)>& note) {
    return worker_host(
        [](const char* name) -> std::optional<std::string> {
            const char* v = std::getenv(name);
            if (!v) return std::nullopt;
            return std::string(v);
        },
        note);
}

}  // namespace granary::server
