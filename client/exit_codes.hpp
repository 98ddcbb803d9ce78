#pragma once
// Exit codes of the granary CLI (also in its --help).
namespace granary::client::exit_code {
constexpr int ok = 0;
constexpr int failure = 1;        // unexpected error (I/O, server error)
constexpr int usage = 2;          // bad command line
constexpr int rejected = 3;       // the input was refused (bad study file, wrong state, bad token)
constexpr int not_found = 4;      // no such study or job
constexpr int unreachable = 5;    // the server did not answer
constexpr int jobs_failed = 6;    // granary run: some jobs failed or were cancelled
constexpr int interrupted = 130;  // SIGINT/SIGTERM; re-run to resume
}  // namespace granary::client::exit_code
