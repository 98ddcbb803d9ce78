#include "cli_options.hpp"

#include <sys/wait.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace granary::bench {
namespace {

TEST(CliOptions, AcceptsWholeNumbersOnly) {
    EXPECT_EQ(option_integer("--seeds", "12"), 12);
    EXPECT_DOUBLE_EQ(option_number("--fines-diameter", "0.0017"), 0.0017);
    EXPECT_THROW(option_integer("--seeds", "2x"), std::invalid_argument);
    EXPECT_THROW(option_integer("--seeds", ""), std::invalid_argument);
    EXPECT_THROW(option_integer("--seeds", "1.5"), std::invalid_argument);
    EXPECT_THROW(option_number("--fines-diameter", "abc"), std::invalid_argument);
}

TEST(CliOptions, TheErrorNamesTheOptionAndTheValue) {
    try {
        option_integer("--particles", "4k");
        FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("--particles"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("'4k'"), std::string::npos) << e.what();
    }
}

// Narrowed to int, 4294967297 read as 1 and 99999999999 as a negative thread count.
TEST(CliOptions, IntOptionsOutsideTheirRangeAreRefusedNamingTheRange) {
    EXPECT_EQ(option_int("--threads", "2", 1, 1024), 2);
    EXPECT_THROW(option_int("--threads", "0", 1, 1024), std::invalid_argument);
    EXPECT_THROW(option_int("--threads", "99999999999", 1, 1024), std::invalid_argument);
    EXPECT_THROW(option_int("--seeds", "4294967297", 1, 10000), std::invalid_argument);
    try {
        option_int("--threads", "-3", 1, 1024);
        FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()), "--threads: -3 is out of range, 1 to 1024");
    }
}

TEST(CliOptions, NumberOptionsOutsideTheirRangeAreRefusedNamingTheRange) {
    EXPECT_DOUBLE_EQ(option_number("--stop-after-discharge-s", "0.2", 0.0, 1e6), 0.2);
    EXPECT_THROW(option_number("--stop-after-discharge-s", "nan", 0.0, 1e6), std::invalid_argument);
    EXPECT_THROW(option_number("--stop-after-discharge-s", "1e7", 0.0, 1e6), std::invalid_argument);
    try {
        option_number("--stop-after-discharge-s", "-0.1", 0.0, 1e6);
        FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()), "--stop-after-discharge-s: -0.1 is out of range, 0 to 1e+06");
    }
}

int exit_status_of(const std::string& args) {
    const std::string command = std::string(GRANARY_BINARY_DIR) + "/bench/bench_settled_bed " + args + " 2>/dev/null";
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Refused before any bed is built: a lone unknown option used to be skipped (argc 2) and the
// default 20 000-particle bed run, and "--particles 4k" read as 4.
TEST(BenchSettledBedOptions, BadArgumentsAreRefusedWithExitStatus2) {
    EXPECT_EQ(exit_status_of("--threads"), 2);
    EXPECT_EQ(exit_status_of("--threads 2"), 2);
    EXPECT_EQ(exit_status_of("--particles 4k"), 2);
    EXPECT_EQ(exit_status_of("--steps"), 2);
    EXPECT_EQ(exit_status_of("--particles 99999999999"), 2);
    EXPECT_EQ(exit_status_of("--fines-diameter 0"), 2);
    EXPECT_EQ(exit_status_of("--help"), 0);
}

}  // namespace
}  // namespace granary::bench
