#include "command_line.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "version.hpp"

namespace granary::cli {

std::string version_line(const std::string& program) {
    return program + " " + granary_version() + " (commit " + granary_commit() + ")";
}

std::string number_text(double v) {
    char buffer[32];
    auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
    if (ec != std::errc()) return std::to_string(v);
    return std::string(buffer, end);
}

namespace {

// Whole text, finite, in [lo, hi]; nullopt otherwise.
std::optional<double> read_number(const std::string& text, double lo, double hi) {
    if (text.empty()) return std::nullopt;
    char* end = nullptr;
    errno = 0;
    const double d = std::strtod(text.c_str(), &end);
    if (*end != '\0' || errno != 0 || !std::isfinite(d) || d < lo || d > hi) return std::nullopt;
    return d;
}

std::optional<long long> read_integer(const std::string& text, long long lo, long long hi) {
    if (text.empty()) return std::nullopt;
    char* end = nullptr;
    errno = 0;
    const long long n = std::strtoll(text.c_str(), &end, 10);
    if (*end != '\0' || errno != 0 || n < lo || n > hi) return std::nullopt;
    return n;
}

// The innermost subcommand the arguments selected, and its full name ("granary results").
std::pair<CLI::App*, std::string> selected_command(CLI::App& app) {
    CLI::App* at = &app;
    std::string name = app.get_name();
    for (;;) {
        auto subs = at->get_subcommands();
        if (subs.empty()) return {at, name};
        at = subs.front();
        name += " " + at->get_name();
    }
}

}  // namespace

CLI::Validator number_in(double lo, double hi) {
    const std::string range = "a number from " + number_text(lo) + " to " + number_text(hi);
    return CLI::Validator(
        [lo, hi, range](std::string& text) -> std::string {
            return read_number(text, lo, hi) ? std::string() : "must be " + range + ", not '" + text + "'";
        },
        "");
}

CLI::Validator integer_in(long long lo, long long hi) {
    const std::string range = "an integer from " + std::to_string(lo) + " to " + std::to_string(hi);
    return CLI::Validator(
        [lo, hi, range](std::string& text) -> std::string {
            return read_integer(text, lo, hi) ? std::string() : "must be " + range + ", not '" + text + "'";
        },
        "");
}

CLI::Option* add_number(CLI::App& app, const std::string& name, double& value, double lo, double hi,
                        const std::string& help, const std::string& type_name) {
    const bool show_default = value >= lo && value <= hi;
    return app.add_option(name, value, help + " (" + number_text(lo) + " to " + number_text(hi) +
                                           (show_default ? "; default " + number_text(value) : std::string()) + ")")
        ->check(number_in(lo, hi))
        ->type_name(type_name);
}

CLI::Option* add_id(CLI::App& app, long long& id, const std::string& name, const std::string& help) {
    return app
        .add_option(name, id, help)
        ->required()
        ->check(CLI::Validator(
            [](std::string& text) -> std::string {
                return read_integer(text, 1, std::numeric_limits<long long>::max())
                           ? std::string()
                           : "must be a positive integer, not '" + text + "'";
            },
            ""))
        ->type_name("");
}

void apply_conventions(CLI::App& app, const std::string& program) {
    app.name(program);
    app.set_help_flag("-h,--help", "print this help and exit");
    app.set_version_flag("--version", version_line(program), "print the version and commit, and exit");
    // Each command names its own options; one that belongs to another is refused, not passed up.
    app.fallthrough(false);
    app.allow_extras(false);
    app.get_formatter()->column_width(34);
}

void parse(CLI::App& app, const std::vector<std::string>& args) {
    std::vector<std::string> reversed(args.rbegin(), args.rend());   // CLI11 takes them last first
    try {
        app.parse(reversed);
    } catch (const CLI::CallForHelp&) {
        throw InfoRequested(app.help());
    } catch (const CLI::CallForAllHelp&) {
        throw InfoRequested(app.help("", CLI::AppFormatMode::All));
    } catch (const CLI::CallForVersion& e) {
        throw InfoRequested(std::string(e.what()) + "\n");
    } catch (const CLI::ExtrasError&) {
        auto [at, name] = selected_command(app);
        const std::vector<std::string> extras = at->remaining(false);
        for (const std::string& a : extras)
            if (a.size() > 1 && a[0] == '-') throw UsageError("unknown option " + a.substr(0, a.find('=')), name);
        throw UsageError("unexpected argument '" + (extras.empty() ? std::string() : extras.front()) + "'", name);
    } catch (const CLI::ArgumentMismatch& e) {
        // CLI11: "--lease: 1 required FLOAT missing", "--case: At Most 1 required but received 2".
        const std::string what = e.what();
        const std::string option = what.substr(0, what.find(':'));
        auto [at, name] = selected_command(app);
        throw UsageError(what.find("missing") != std::string::npos ? option + " needs a value"
                                                                   : option + " given more than once",
                         name);
    } catch (const CLI::RequiredError& e) {
        auto [at, name] = selected_command(app);
        const std::vector<std::string> extras = at->remaining(false);
        if (at->get_require_subcommand_min() > 0 && at->get_subcommands().empty()) {
            if (extras.empty()) throw UsageError("a command is needed", name);
            const std::string& first = extras.front();
            throw UsageError(first.size() > 1 && first[0] == '-' ? "unknown option " + first.substr(0, first.find('='))
                                                                 : "unknown command '" + first + "'",
                             name);
        }
        throw UsageError(e.what(), name);
    } catch (const CLI::ParseError& e) {
        throw UsageError(e.what(), selected_command(app).second);
    }
}

int report_usage_error(const UsageError& e, const std::string& program) {
    const std::string& command = e.command.empty() ? program : e.command;
    std::fprintf(stderr, "%s: %s (see %s --help)\n", command.c_str(), e.what(), command.c_str());
    return kUsageExitCode;
}

int report_info(const InfoRequested& info) {
    std::fputs(info.what(), stdout);
    return 0;
}

std::optional<int> parse_main(CLI::App& app, int argc, char** argv) {
    try {
        parse(app, to_args(argc, argv));
        return std::nullopt;
    } catch (const InfoRequested& info) {
        return report_info(info);
    } catch (const UsageError& e) {
        return report_usage_error(e, app.get_name());
    }
}

std::vector<std::string> to_args(int argc, char** argv, int first) {
    std::vector<std::string> args;
    for (int i = first; i < argc; ++i) args.emplace_back(argv[i]);
    return args;
}

std::optional<std::string> env(const char* name) {
    const char* v = std::getenv(name);
    if (!v || !*v) return std::nullopt;
    return std::string(v);
}

std::vector<std::string> split_list(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::size_t at = 0;
    while (at <= s.size()) {
        const std::size_t end = std::min(s.find(sep, at), s.size());
        if (end > at) out.push_back(s.substr(at, end - at));
        at = end + 1;
    }
    return out;
}

}  // namespace granary::cli
