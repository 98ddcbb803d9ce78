#include "slurm_command.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "backend.hpp"
#include "exit_codes.hpp"
#include "granary_slurm_script.hpp"

namespace granary::client {

namespace {

// The variables the job gets from sbatch's environment (--export): values never on a command line.
constexpr const char* kExported[] = {"GRANARY_SERVER", "GRANARY_TOKEN", "GRANARY_STUDY_ID", "GRANARY_WORKER",
                                     "GRANARY_CHECKPOINT_EVERY_S"};

bool only(const std::string& text, const char* allowed) { return text.find_first_not_of(allowed) == std::string::npos; }

// A validator: a value of 1 to max_size characters, all of them in `allowed`; else `reason`.
CLI::Validator made_of(const char* allowed, std::size_t max_size, const std::string& reason) {
    return CLI::Validator(
        [=](const std::string& v) { return !v.empty() && v.size() <= max_size && only(v, allowed) ? std::string() : reason; },
        "", "");
}

std::string default_worker_program() {
    std::error_code ec;
    const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        const std::filesystem::path beside = self.parent_path() / "granary-worker";
        if (std::filesystem::exists(beside, ec)) return beside.string();
    }
    return "granary-worker";
}

bool is_loopback_url(const std::string& url) {
    const auto host_at = url.find("://");
    const std::string rest = host_at == std::string::npos ? url : url.substr(host_at + 3);
    return rest.rfind("127.", 0) == 0 || rest.rfind("localhost", 0) == 0 || rest.rfind("[::1]", 0) == 0;
}

struct Sbatch {
    int status = -1;
    std::string out;
};

// Runs sbatch with `args`, the script on its stdin and `environment` added to its own: no shell
// in between, so nothing is parsed twice and no value shows in a command line.
Sbatch run_sbatch(const std::string& program, const std::vector<std::string>& args,
                  const std::vector<std::pair<std::string, std::string>>& environment, const std::string& script) {
    int in[2], out[2];
    if (pipe(in) != 0 || pipe(out) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
    if (pid == 0) {
        dup2(in[0], STDIN_FILENO);
        dup2(out[1], STDOUT_FILENO);
        close(in[0]), close(in[1]), close(out[0]), close(out[1]);
        for (const auto& [name, value] : environment) setenv(name.c_str(), value.c_str(), 1);
        std::vector<char*> argv{const_cast<char*>(program.c_str())};
        for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        execvp(program.c_str(), argv.data());
        std::fprintf(stderr, "granary slurm submit: cannot run %s: %s\n", program.c_str(), std::strerror(errno));
        _exit(127);
    }
    close(in[0]);
    close(out[1]);
    // sbatch reads the whole script before it answers; a script this small fits the pipe anyway.
    auto previous = std::signal(SIGPIPE, SIG_IGN);
    for (std::size_t done = 0; done < script.size();) {
        const ssize_t n = write(in[1], script.data() + done, script.size() - done);
        if (n <= 0) break;
        done += static_cast<std::size_t>(n);
    }
    close(in[1]);
    std::signal(SIGPIPE, previous);
    Sbatch result;
    char buffer[4096];
    for (ssize_t n; (n = read(out[0], buffer, sizeof buffer)) > 0;) result.out.append(buffer, static_cast<std::size_t>(n));
    close(out[0]);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    result.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return result;
}

}  // namespace

void add_slurm_submit_options(CLI::App& command, SlurmSubmitLine& line) {
    cli::add_id(command, line.study_id, "STUDY_ID", "the study whose jobs the workers run");
    cli::add_integer(command, "--workers", line.workers, 1, 100000, "array tasks, one granary-worker each");
    command
        .add_option("--partition", line.partition, "Slurm partition(s), comma-separated (default: the cluster's)")
        ->type_name("P")
        ->check(made_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_.,-", 200,
                        "must be partition names (letters, digits, _ . -), comma-separated"));
    command
        .add_option("--time", line.time_limit, "time limit of each task, as sbatch --time (MM, HH:MM:SS, D-HH:MM)")
        ->type_name("T")
        ->check(made_of("0123456789:-", 20, "must be a Slurm time: digits with ':' and '-' (MM, HH:MM:SS, D-HH:MM:SS)"));
    cli::add_integer(command, "--cpus-per-task", line.cpus_per_task, 1, 4096, "CPUs of each task");
    command.add_option("--server", line.server, "the server's URL as the compute nodes reach it (default $GRANARY_SERVER)")
        ->type_name("URL");
    command.add_option("--token", line.token, "bearer token (default $GRANARY_TOKEN); passed to the job in its environment")
        ->type_name("TOKEN");
    command.add_option("--worker", line.worker_program,
                       "the granary-worker program on the compute nodes (default: the one beside this granary)")
        ->type_name("PATH");
    command.add_option("--output", line.output, "each task's log, as sbatch --output (%A job, %a task)")->type_name("PATTERN");
    command.add_option("--sbatch", line.sbatch, "the sbatch program")->type_name("PATH");
    cli::add_number(command, "--checkpoint-every", line.checkpoint_every_s, 1, 86400, "wall seconds between checkpoints");
    command.add_flag("--print", line.print_only, "print the sbatch command line and script; submit nothing");
}

std::vector<std::string> sbatch_arguments(const SlurmSubmitLine& line) {
    std::vector<std::string> args{"--parsable",
                                  "--job-name=granary-study-" + std::to_string(line.study_id),
                                  "--array=1-" + std::to_string(line.workers),
                                  "--cpus-per-task=" + std::to_string(line.cpus_per_task),
                                  "--output=" + line.output};
    if (!line.partition.empty()) args.push_back("--partition=" + line.partition);
    if (!line.time_limit.empty()) args.push_back("--time=" + line.time_limit);
    std::string exported = "--export=ALL";
    for (const char* name : kExported) exported += std::string(",") + name;
    args.push_back(exported);
    return args;
}

int slurm_submit(SlurmSubmitLine line) {
    const std::string command = "granary slurm submit";
    if (line.server.empty()) line.server = cli::env("GRANARY_SERVER").value_or("http://127.0.0.1:8080");
    if (line.token.empty()) line.token = cli::env("GRANARY_TOKEN").value_or("");
    if (line.token.empty()) throw cli::UsageError("the workers need the server's token: set GRANARY_TOKEN or give --token", command);
    if (line.worker_program.empty()) line.worker_program = default_worker_program();
    char every[32];
    std::snprintf(every, sizeof every, "%g", line.checkpoint_every_s);
    const std::vector<std::pair<std::string, std::string>> environment{
        {"GRANARY_SERVER", line.server},
        {"GRANARY_TOKEN", line.token},
        {"GRANARY_STUDY_ID", std::to_string(line.study_id)},
        {"GRANARY_WORKER", line.worker_program},
        {"GRANARY_CHECKPOINT_EVERY_S", every}};
    const std::vector<std::string> args = sbatch_arguments(line);
    if (line.print_only) {
        for (const auto& [name, value] : environment)
            std::printf("%s=%s\n", name.c_str(), name == "GRANARY_TOKEN" ? "(from the environment)" : value.c_str());
        std::printf("%s", line.sbatch.c_str());
        for (const auto& a : args) std::printf(" %s", a.c_str());
        std::printf(" < granary-workers.sbatch\n\n%s", generated::kWorkersSbatch);
        return exit_code::ok;
    }
    // The study must exist (and the server answer) before any node is asked for.
    const nlohmann::json study = http_backend(line.server, line.token)->study(line.study_id);
    if (is_loopback_url(line.server))
        std::fprintf(stderr, "%s: note: %s is a loopback address; only tasks on this machine reach it\n",
                     command.c_str(), line.server.c_str());
    const Sbatch sbatch = run_sbatch(line.sbatch, args, environment, generated::kWorkersSbatch);
    if (sbatch.status != 0) {
        std::fprintf(stderr, "%s: %s failed (exit %d)%s%s\n", command.c_str(), line.sbatch.c_str(), sbatch.status,
                     sbatch.out.empty() ? "" : ": ", sbatch.out.c_str());
        return exit_code::failure;
    }
    // --parsable: "JOBID" or "JOBID;CLUSTER".
    std::string job_id = sbatch.out.substr(0, sbatch.out.find_first_of(";\r\n"));
    if (job_id.empty() || !only(job_id, "0123456789")) {
        std::fprintf(stderr, "%s: sbatch answered '%s', not a job id\n", command.c_str(), sbatch.out.c_str());
        return exit_code::failure;
    }
    std::printf("Slurm job %s: %d workers (array 1-%d, %d CPUs each) for study %lld (%s) on %s\n", job_id.c_str(),
                line.workers, line.workers, line.cpus_per_task, line.study_id,
                study.value("name", std::string("?")).c_str(), line.server.c_str());
    return exit_code::ok;
}

}  // namespace granary::client
