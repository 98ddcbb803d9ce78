// The one option parser (command_line/command_line.hpp, CLI11) as every Granary program uses it,
// and a bench program run with bad arguments.
#include "command_line.hpp"

#include <sys/wait.h>

#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "version.hpp"

namespace granary::cli {
namespace {

struct Demo {
    CLI::App app;
    double lease = 30;
    int threads = 2;
    long long id = 0;
    std::string file;
    bool csv = false;
    CLI::App* results = nullptr;
    Demo() {
        apply_conventions(app, "demo");
        app.require_subcommand(1);
        results = app.add_subcommand("results", "a study's results");
        add_id(*results, id, "STUDY_ID", "the study");
        add_number(*results, "--lease", lease, 1, 86400, "seconds");
        add_integer(*results, "--threads", threads, 1, 1024, "threads");
        results->add_flag("--csv", csv, "CSV");
        auto* submit = app.add_subcommand("submit", "submit a file");
        submit->add_option("FILE", file)->required();
    }
};

// The usage error of parsing args with the demo's command line ("" when it parsed).
std::string usage_error(const std::vector<std::string>& args, std::string* command = nullptr) {
    Demo d;
    try {
        parse(d.app, args);
    } catch (const UsageError& e) {
        if (command) *command = e.command;
        return e.what();
    }
    return "";
}

TEST(CommandLine, RangeBoundsArePrintedAsWritten) {
    EXPECT_EQ(number_text(86400), "86400");
    EXPECT_EQ(number_text(0.01), "0.01");
    EXPECT_EQ(number_text(1), "1");
    EXPECT_EQ(number_text(0.00368), "0.00368");
    EXPECT_EQ(usage_error({"results", "1", "--lease", "0.5"}), "--lease: must be a number from 1 to 86400, not '0.5'");
    EXPECT_EQ(usage_error({"results", "1", "--threads", "-3"}), "--threads: must be an integer from 1 to 1024, not '-3'");
}

TEST(CommandLine, NumbersAreReadWholeAndWithinTheirRange) {
    Demo d;
    parse(d.app, {"results", "7", "--lease=12.5", "--threads", "4", "--csv"});
    EXPECT_EQ(d.id, 7);
    EXPECT_DOUBLE_EQ(d.lease, 12.5);
    EXPECT_EQ(d.threads, 4);
    EXPECT_TRUE(d.csv);
    for (const char* bad : {"2x", "", "1.5", "99999999999", "4294967297", "0"})
        EXPECT_NE(usage_error({"results", "1", "--threads", bad}).find("--threads: must be an integer"), std::string::npos)
            << bad;
    for (const char* bad : {"soon", "nan", "inf", "1e9", "30s"})
        EXPECT_NE(usage_error({"results", "1", "--lease", bad}).find("--lease: must be a number"), std::string::npos) << bad;
    EXPECT_EQ(usage_error({"results", "x"}), "STUDY_ID: must be a positive integer, not 'x'");
    EXPECT_EQ(usage_error({"results", "0"}), "STUDY_ID: must be a positive integer, not '0'");
}

TEST(CommandLine, UnknownOptionsAndExtraArgumentsAreRefusedNamingThem) {
    std::string command;
    EXPECT_EQ(usage_error({"results", "1", "-d", "x"}, &command), "unknown option -d");
    EXPECT_EQ(command, "demo results");
    EXPECT_EQ(usage_error({"results", "1", "--colour=red"}), "unknown option --colour");
    EXPECT_EQ(usage_error({"results", "1", "2"}), "unexpected argument '2'");
    EXPECT_EQ(usage_error({"frobnicate"}), "unknown command 'frobnicate'");
    EXPECT_EQ(usage_error({}), "a command is needed");
    EXPECT_EQ(usage_error({"--colour", "red"}), "unknown option --colour");
    EXPECT_EQ(usage_error({"results", "1", "--lease"}), "--lease needs a value");
    // An option of one command is not taken by another.
    EXPECT_EQ(usage_error({"submit", "f.json", "--csv"}), "unknown option --csv");
}

TEST(CommandLine, AListOptionSplitsAtItsSeparatorAndDropsEmptyItems) {
    EXPECT_EQ(granary::cli::split_list("a,b,,c,", ','), (std::vector<std::string>{"a", "b", "c"}));
    EXPECT_EQ(granary::cli::split_list("", ','), std::vector<std::string>{});
    EXPECT_EQ(granary::cli::split_list("one", ','), std::vector<std::string>{"one"});
}

TEST(CommandLine, DoubleDashEndsTheOptions) {
    Demo d;
    parse(d.app, {"submit", "--", "--lease.json"});
    EXPECT_EQ(d.file, "--lease.json");
}

TEST(CommandLine, HelpOnEveryCommandAndTheVersionAreAnsweredWithTheirText) {
    auto info = [](const std::vector<std::string>& args) {
        Demo d;
        try {
            parse(d.app, args);
        } catch (const InfoRequested& i) {
            return std::string(i.what());
        }
        return std::string("parsed");
    };
    EXPECT_NE(info({"--help"}).find("Usage: demo"), std::string::npos);
    const std::string results_help = info({"results", "-h"});
    EXPECT_NE(results_help.find("Usage: demo results"), std::string::npos) << results_help;
    EXPECT_NE(results_help.find("(1 to 86400; default 30)"), std::string::npos) << results_help;
    EXPECT_NE(info({"submit", "--help"}).find("Usage: demo submit"), std::string::npos);
    EXPECT_EQ(info({"--version"}),
              std::string("demo ") + granary_version() + " (commit " + granary_commit() + ")\n");
}

int exit_status_of(const std::string& args) {
    const std::string command = std::string(GRANARY_BINARY_DIR) + "/bench/bench_settled_bed " + args + " >/dev/null 2>&1";
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Refused before any bed is built, so a mistyped command fails at once instead of running the
// default 20 000-particle bed: an unknown option alone or with a value, "--particles 4k" (not 4).
TEST(BenchSettledBedOptions, BadArgumentsAreRefusedWithExitStatus2) {
    EXPECT_EQ(exit_status_of("--threads"), 2);
    EXPECT_EQ(exit_status_of("--threads 2"), 2);
    EXPECT_EQ(exit_status_of("--particles 4k"), 2);
    EXPECT_EQ(exit_status_of("--steps"), 2);
    EXPECT_EQ(exit_status_of("--particles 99999999999"), 2);
    EXPECT_EQ(exit_status_of("--fines-diameter 0"), 2);
    EXPECT_EQ(exit_status_of("extra"), 2);
    EXPECT_EQ(exit_status_of("--thread-counts 0"), 2);
    EXPECT_EQ(exit_status_of("--thread-counts 1,x"), 2);
    EXPECT_EQ(exit_status_of("--bed"), 2);
    EXPECT_EQ(exit_status_of("--help"), 0);
    EXPECT_EQ(exit_status_of("--version"), 0);
}

}  // namespace
}  // namespace granary::cli
