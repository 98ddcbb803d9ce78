#pragma once
// Granary's command lines, all parsed by CLI11 with the same conventions: -h/--help on every
// command, --version (release and commit), "--" ends the options, unknown options and extra
// arguments refused, numbers read whole and checked against a range printed as written. A usage
// error names the option and exits 2; help and version go to stdout and exit 0.
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace granary::cli {

// The command line is wrong. `command` is the (sub)command it was given to ("granary results"),
// empty when not known; what() names the option or argument and the reason.
struct UsageError : std::runtime_error {
    explicit UsageError(const std::string& message, std::string command_name = "")
        : std::runtime_error(message), command(std::move(command_name)) {}
    std::string command;
};

// --help or --version was asked for: what() is the text to print (stdout, exit 0).
struct InfoRequested : std::runtime_error {
    using std::runtime_error::runtime_error;
};

constexpr int kUsageExitCode = 2;

// "granary 0.1.0 (commit 9f5246c1a2b3)".
std::string version_line(const std::string& program);

// A range bound as written: the shortest text that reads back as the same double (86400, 0.01,
// 1e+06), never std::to_string's 86400.000000.
std::string number_text(double v);

// The whole text must be a finite number (an integer) from lo to hi, else "must be a number from
// 1 to 86400, not 'soon'". CLI11 prefixes the option's name.
CLI::Validator number_in(double lo, double hi);
CLI::Validator integer_in(long long lo, long long hi);

// Options checked by those validators, their help ending in the range and the default
// ("wall seconds between checkpoints (0.01 to 86400; default 60)"). `value` keeps its default
// when the option is not given; one outside the range (a "not given" marker) is not shown.
CLI::Option* add_number(CLI::App& app, const std::string& name, double& value, double lo, double hi,
                        const std::string& help, const std::string& type_name = "S");
template <class Int>
CLI::Option* add_integer(CLI::App& app, const std::string& name, Int& value, long long lo, long long hi,
                         const std::string& help, const std::string& type_name = "N") {
    // A default outside the range is a "not given" marker, not a value to advertise.
    const bool show_default = value >= lo && value <= hi;
    return app.add_option(name, value, help + " (" + std::to_string(lo) + " to " + std::to_string(hi) +
                                           (show_default ? "; default " + std::to_string(value) : std::string()) + ")")
        ->check(integer_in(lo, hi))
        ->type_name(type_name);
}
// A required positional ID (a positive integer): "STUDY_ID: must be a positive integer, not 'x'".
CLI::Option* add_id(CLI::App& app, long long& id, const std::string& name, const std::string& help);

// -h/--help, --version and the help layout of every Granary program; subcommands added later
// inherit them (--version is answered at the top level).
void apply_conventions(CLI::App& app, const std::string& program);

// Parses args (without the program name). Throws InfoRequested for --help (the help of the
// command it was given to) or --version, UsageError for anything wrong ("unknown option -d",
// "--lease: must be ...", "unexpected argument 'x'").
void parse(CLI::App& app, const std::vector<std::string>& args);

// Prints a usage error as "COMMAND: REASON (see COMMAND --help)" on stderr; returns 2.
int report_usage_error(const UsageError& e, const std::string& program);
// Prints the help or version text on stdout; returns 0.
int report_info(const InfoRequested& info);

// Runs main_body(args); --help, --version and usage errors end it as above.
template <class Body>
int run_guarded(const std::string& program, Body&& main_body) {
    try {
        return main_body();
    } catch (const InfoRequested& info) {
        return report_info(info);
    } catch (const UsageError& e) {
        return report_usage_error(e, program);
    }
}

// For a main(): parses argv; nullopt to go on, else the exit code once the help, the version
// (0) or the usage error (2) is printed.
std::optional<int> parse_main(CLI::App& app, int argc, char** argv);

std::vector<std::string> to_args(int argc, char** argv, int first = 1);
// The environment variable, or nullopt when unset or empty.
std::optional<std::string> env(const char* name);

// "a,b,,c" split at sep, empty items dropped: a list option's value.
std::vector<std::string> split_list(const std::string& s, char sep);

}  // namespace granary::cli
