// End-to-end runs of a tiny silo: fill, settle, discharge, measurements; jam detection;
// checkpoint-resume bit-exactness.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include "silo/silo_run.hpp"

using namespace granary::silo;

namespace {

SiloCase tiny_silo(double fines_fraction) {
    SiloCase c;
    c.name = "tiny";
    c.geometry.bin_diameter_m = 0.05;
    c.geometry.bin_height_m = 0.06;
    c.geometry.outlet_diameter_m = 0.022;  // 6 coarse diameters: flows freely
    c.fill_mass_kg = 0.008;
    SpeciesSpec coarse;
    coarse.name = "coarse";
    coarse.mass_fraction = 1.0 - fines_fraction;
    c.species.push_back(coarse);
    if (fines_fraction > 0) {
        SpeciesSpec fines;
        fines.name = "fines";
        fines.diameter_m = 0.0017;
        fines.mass_fraction = fines_fraction;
        c.species.push_back(fines);
        c.diameter_ratio = 0.00368 / 0.0017;
        c.fines_fraction = fines_fraction;
    }
    c.filling.region_radius_m = 0.02;
    c.filling.region_z_min_m = 0.01;
    c.filling.region_z_max_m = 0.06;
    c.filling.insertion_rate_per_s = 100000;
    c.run.threads = 1;
    c.run.max_fill_time_s = 1.0;
    c.run.max_settle_time_s = 0.5;
    c.run.max_discharge_time_s = 3.0;
    c.run.jam_time_s = 0.2;
    c.run.segregation_samples = 10;
    c.run.seed = 42;
    return c;
}

// Masses of one grain of the tiny silo's species (diameters are volume-equivalent, so a dimer
// weighs what its sphere would).
const double kCoarseGrainKg = 1348 * 3.14159265 / 6 * std::pow(0.00368, 3);
const double kFinesGrainKg = 1348 * 3.14159265 / 6 * std::pow(0.0017, 3);

// The fill reaches each species' target mass to within one grain.
void expect_fill_to_within_one_grain(const SiloResult& r) {
    ASSERT_EQ(r.fill.size(), 2u);
    EXPECT_NEAR(r.fill[0].achieved_kg, r.fill[0].target_kg, kCoarseGrainKg);
    EXPECT_NEAR(r.fill[1].achieved_kg, r.fill[1].target_kg, kFinesGrainKg);
}

double total_discharged(const TimeSample& s) {
    double m = 0;
    for (double d : s.discharged_kg) m += d;
    return m;
}

}  // namespace

TEST(SiloRun, TinyBinarySiloFillsDischargesAndMeasures) {
    const SiloCase c = tiny_silo(0.3);
    const SiloResult r = run_silo_case(c);

    expect_fill_to_within_one_grain(r);
    ASSERT_EQ(r.fill.size(), 2u);
    EXPECT_GT(r.fill[1].count, r.fill[0].count);

    EXPECT_FALSE(r.jammed);
    EXPECT_NEAR(r.mass_left_kg, 0.0, 1e-12);
    ASSERT_TRUE(r.flow.valid);
    // Beverloo for this outlet is about 0.045 kg/s: the DEM must land in the same range.
    EXPECT_GT(r.flow.rate_kg_s, 0.015);
    EXPECT_LT(r.flow.rate_kg_s, 0.15);
    EXPECT_GT(r.flow.r_squared, 0.95);
    EXPECT_GT(r.flow.window_end_s, r.flow.window_start_s);

    // Time series every 1 ms, discharged mass non-decreasing, ends at the fill mass.
    ASSERT_GT(r.series.size(), 10u);
    EXPECT_NEAR(r.series[1].time_s - r.series[0].time_s, 1e-3, 1e-9);
    for (std::size_t k = 1; k < r.series.size(); ++k)
        EXPECT_GE(total_discharged(r.series[k]), total_discharged(r.series[k - 1]));
    EXPECT_NEAR(total_discharged(r.series.back()), r.fill[0].achieved_kg + r.fill[1].achieved_kg, 1e-12);

    // Segregation curve: samples cover the stream; the mass-weighted mean ratio is 1.
    ASSERT_GE(r.segregation.size(), 5u);
    EXPECT_NEAR(r.segregation.back().cumulative_mass_ratio, 1.0, 1e-9);
    double weighted = 0, mass = 0;
    for (const SegregationSample& s : r.segregation) {
        weighted += s.fines_ratio * s.mass_kg;
        mass += s.mass_kg;
    }
    EXPECT_NEAR(weighted / mass, 1.0, 1e-9);
    EXPECT_NEAR(r.arteaga_tuzun_limit, 4.0 / (4.0 + c.diameter_ratio), 1e-12);

    // Porosity is measured, or the result says why not (and gives no Beverloo figure).
    const bool says_why = std::any_of(r.warnings.begin(), r.warnings.end(),
                                      [](const std::string& w) { return w.rfind("porosity: not measured", 0) == 0; });
    if (std::isnan(r.porosity)) {
        EXPECT_TRUE(says_why);
        EXPECT_TRUE(std::isnan(r.beverloo_kg_s));   // no figure, not a zero
    } else {
        EXPECT_FALSE(says_why);
        EXPECT_GT(r.porosity, 0.3);
        EXPECT_LT(r.porosity, 0.5);
        EXPECT_GT(r.beverloo_kg_s, 0.0);
    }
}

TEST(SiloRun, DimerGrainsFillDischargeAndLeaveTheSiloWhole) {
    SiloCase c = tiny_silo(0.3);
    c.geometry.outlet_diameter_m = 0.03;   // dimers can arch in the 22 mm outlet: this test is about accounting
    c.species[0].aspect_ratio = 1.6;   // coarse dimers
    c.species[1].aspect_ratio = 1.4;   // fines dimers
    const SiloResult r = run_silo_case(c);

    // Fill by mass.
    expect_fill_to_within_one_grain(r);
    ASSERT_EQ(r.fill.size(), 2u);
    EXPECT_NEAR(static_cast<double>(r.fill[0].count), r.fill[0].achieved_kg / kCoarseGrainKg, 0.01)
        << "counts are grains, not member spheres";
    EXPECT_EQ(r.particle_count, r.fill[0].count + r.fill[1].count);

    EXPECT_FALSE(r.jammed);
    EXPECT_NEAR(r.mass_left_kg, 0.0, 1e-12);
    ASSERT_TRUE(r.flow.valid);
    EXPECT_GT(r.flow.rate_kg_s, 0.015);
    EXPECT_LT(r.flow.rate_kg_s, 0.15);
    EXPECT_NEAR(total_discharged(r.series.back()), r.fill[0].achieved_kg + r.fill[1].achieved_kg, 1e-12);
    EXPECT_EQ(r.series.back().particles_inside, 0);
    EXPECT_EQ(r.series.front().particles_inside, r.particle_count);
    ASSERT_GE(r.segregation.size(), 5u);
    EXPECT_NEAR(r.segregation.back().cumulative_mass_ratio, 1.0, 1e-9);
}

TEST(SiloRun, BlockedOutletIsReportedAsJammedNotAsZeroFlow) {
    SiloCase c = tiny_silo(0.0);
    c.geometry.outlet_diameter_m = 0.005;  // narrower than 1.5 coarse diameters: a stable arch
    const SiloResult r = run_silo_case(c);
    EXPECT_TRUE(r.jammed);
    EXPECT_FALSE(r.flow.valid);
    EXPECT_GT(r.mass_left_kg, 0.5 * c.fill_mass_kg);
}

namespace {

// Runs `c` with `hooks` plus a checkpoint file, stops it mid-discharge, and resumes it to the end.
// A path of its own under the temporary folder: suites of several build trees may run at once.
std::filesystem::path private_temp_path(const std::string& name) {
    return std::filesystem::temp_directory_path() / (std::to_string(::getpid()) + "-" + name);
}

// Runs c until its `report`-th discharge progress report and interrupts it there: the checkpoint
// is left at `path`, and `hooks` are ready to resume from it.
void interrupt_at_discharge_report(const SiloCase& c, RunHooks& hooks, const std::string& path, int report) {
    std::filesystem::remove(path);
    std::atomic<bool> stop{false};
    hooks.checkpoint_path = path;
    hooks.stop_requested = &stop;
    hooks.progress_every_s = 0.0;
    int calls = 0;
    hooks.on_progress = [&](const RunProgress& p) {
        if (p.phase == "discharge" && ++calls == report) stop = true;
    };
    EXPECT_THROW(run_silo_case(c, hooks), RunInterrupted);
    EXPECT_TRUE(std::filesystem::exists(path));
    hooks.stop_requested = nullptr;
    hooks.on_progress = nullptr;
}

SiloResult interrupt_mid_discharge_and_resume(const SiloCase& c, RunHooks hooks, const std::string& checkpoint_name) {
    const std::string path = private_temp_path(checkpoint_name).string();
    interrupt_at_discharge_report(c, hooks, path, 20);
    const SiloResult resumed = run_silo_case(c, hooks);
    std::filesystem::remove(path);
    return resumed;
}

std::string read_text(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

std::size_t count_of(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

}  // namespace

TEST(SiloRun, ResumedRunEndsBitIdenticalToAnUninterruptedOne) {
    const SiloCase c = tiny_silo(0.3);
    const SiloResult reference = run_silo_case(c);
    const SiloResult resumed = interrupt_mid_discharge_and_resume(c, {}, "granary_test_resume.ckpt");

    ASSERT_EQ(resumed.series.size(), reference.series.size());
    for (std::size_t k = 0; k < reference.series.size(); ++k)
        ASSERT_EQ(resumed.series[k].discharged_kg, reference.series[k].discharged_kg) << "sample " << k;
    EXPECT_EQ(resumed.flow.rate_kg_s, reference.flow.rate_kg_s);
    EXPECT_TRUE(resumed.porosity == reference.porosity || (std::isnan(resumed.porosity) && std::isnan(reference.porosity)));
    EXPECT_EQ(resumed.steps, reference.steps);
}

// A resumed run extrapolates its ETA from the work done since it resumed: at its first report,
// with nothing done yet in this process, the ETA is unknown, not the whole run's fraction over
// a fraction of a second of wall time.
TEST(SiloRun, AResumedRunsFirstReportHasNoEtaFromWorkItDidNotDo) {
    const SiloCase c = tiny_silo(0.3);
    const std::string path = private_temp_path("granary_test_eta.ckpt").string();
    RunHooks hooks;
    interrupt_at_discharge_report(c, hooks, path, 20);
    std::vector<RunProgress> reports;
    hooks.on_progress = [&](const RunProgress& p) { reports.push_back(p); };
    run_silo_case(c, hooks);
    std::filesystem::remove(path);
    ASSERT_GE(reports.size(), 2u);
    EXPECT_GT(reports.front().fraction_done, 0.4);  // resumed mid-discharge
    EXPECT_EQ(reports.front().eta_s, -1.0);
}

// The checkpoint's bytes are fixed by its format: the one written when a run of a fixed case
// is interrupted at a fixed point has a known digest (a change of layout or order shows here).
TEST(SiloRun, TheCheckpointOfAFixedInterruptionHasTheFormatsBytes) {
    const SiloCase c = tiny_silo(0.3);
    const std::string path = private_temp_path("granary_test_format.ckpt").string();
    RunHooks hooks;
    interrupt_at_discharge_report(c, hooks, path, 3);
    std::ifstream in(path, std::ios::binary);
    std::stringstream bytes;
    bytes << in.rdbuf();
    std::filesystem::remove(path);
    std::uint64_t digest = 14695981039346656037ULL;  // FNV-1a
    for (unsigned char ch : bytes.str()) digest = (digest ^ ch) * 1099511628211ULL;
    std::printf("[checkpoint] %zu bytes, digest %016llx\n", bytes.str().size(), static_cast<unsigned long long>(digest));
    EXPECT_EQ(bytes.str().size(), std::size_t{392965});
    EXPECT_EQ(digest, std::uint64_t{0x09992126bd961379});
}

TEST(SiloRun, VtkSnapshotsFormOneParaViewSeriesAcrossAResume) {
    SiloCase c = tiny_silo(0.3);
    c.run.vtk_interval_s = 0.1;
    const auto root = private_temp_path("granary_test_vtk");
    std::filesystem::remove_all(root);
    RunHooks straight, resumed;
    straight.snapshot_dir = (root / "straight").string();
    resumed.snapshot_dir = (root / "resumed").string();
    const SiloResult r = run_silo_case(c, straight);
    interrupt_mid_discharge_and_resume(c, resumed, "granary_test_vtk.ckpt");

    const std::string pvd = read_text(root / "straight" / "run.pvd");
    const double run_time = r.fill_time_s + r.settle_time_s + r.discharge_time_s;
    const std::size_t snapshots = count_of(pvd, "particles_");
    EXPECT_GE(snapshots, static_cast<std::size_t>(run_time / c.run.vtk_interval_s)) << pvd;
    EXPECT_EQ(count_of(pvd, "walls.vtp"), snapshots) << "the walls are part 1 of every time step";
    EXPECT_EQ(read_text(root / "resumed" / "run.pvd"), pvd) << "a resumed run continues the same series";

    const std::string first = read_text(root / "straight" / "particles_00000.vtp");
    for (const char* field : {"\"id\"", "\"type\"", "\"radius\"", "\"velocity\"", "\"angular_velocity\"", "\"force\""})
        EXPECT_NE(first.find(field), std::string::npos) << field;
    EXPECT_TRUE(std::filesystem::exists(root / "straight" / "walls.vtp"));
    std::filesystem::remove_all(root);
}
