#pragma once
// A small command-line reader: "--name value", "--name=value", flags and positionals, with
// errors that say which argument is wrong. Shared by granary, granary-server, granary-worker.
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace granary::server {

struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

class CliArgs {
public:
    // value_options take a value; flags do not. Anything else starting with "--" is an error.
    CliArgs(const std::vector<std::string>& args, const std::set<std::string>& value_options,
            const std::set<std::string>& flags);

    bool flag(const std::string& name) const { return flags_.count(name) > 0; }
    std::optional<std::string> value(const std::string& name) const;
    std::string value_or(const std::string& name, const std::string& fallback) const;
    double number(const std::string& name, double fallback, double min, double max) const;
    long long integer(const std::string& name, long long fallback, long long min, long long max) const;
    const std::vector<std::string>& positionals() const { return positionals_; }

private:
    std::map<std::string, std::string> values_;
    std::set<std::string> flags_;
    std::vector<std::string> positionals_;
};

std::vector<std::string> to_args(int argc, char** argv, int first = 1);
// The environment variable, or nullopt when unset or empty.
std::optional<std::string> env(const char* name);

}  // namespace granary::server
