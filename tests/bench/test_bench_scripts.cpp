// The parsers of the bench scripts, on small made-up inputs whose figures are known:
// bench/liggghts/whole_run.py (LIGGGHTS's log and CPU trace, run_case's phases) and
// bench/scaling_model.py (perf profiles -> per-phase serial fractions -> predicted speed-ups),
// bench/liggghts/vs_report.py (vs_liggghts.sh's report of its timed runs, against the targets).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

struct Scratch {
    fs::path dir;
    explicit Scratch(const std::string& name) : dir(fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    ~Scratch() { fs::remove_all(dir); }
    std::string write(const std::string& file, const std::string& text) const {
        std::ofstream(dir / file) << text;
        return (dir / file).string();
    }
};

bool have_python() { return std::system("python3 -c 'import json' >/dev/null 2>&1") == 0; }

// Runs a script of the source tree with python3; returns its exit status, its stderr in *err.
int run_script(const std::string& script, const std::string& args, const Scratch& s, std::string* err = nullptr) {
    const std::string err_path = (s.dir / "stderr.txt").string();
    const std::string command = "python3 " + std::string(GRANARY_SOURCE_DIR) + "/" + script + " " + args +
                                " >" + (s.dir / "stdout.txt").string() + " 2>" + err_path;
    const int status = std::system(command.c_str());
    if (err) {
        std::ifstream in(err_path);
        std::stringstream text;
        text << in.rdbuf();
        *err = text.str();
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

nlohmann::json read_json(const std::string& path) {
    std::ifstream in(path);
    return nlohmann::json::parse(in);
}

// A make_deck.py full-mode log in miniature: two fill chunks (the last insertion at step 1201,
// in the second), one settle chunk, GRANARY_SETTLED, two discharge chunks.
std::string liggghts_log(bool settled = true) {
    std::string log =
        "run 1000 pre no post no\n"
        "    Step    Atoms             kt             kr            CPU \n"
        "       0        0              0              0              0 \n"
        "INFO: Particle insertion ins: inserted 1000 particle templates (mass 1.0e-02) at step 1\n"
        "    1000     1000            0.1            0.1            0.5 \n"
        "Loop time of 0.5 on 1 procs for 1000 steps with 1000 atoms, finish time Tue Dec 22 15:21:20 2026\n"
        "run 1000 pre no post no\n"
        "    Step    Atoms             kt             kr            CPU \n"
        "    1000     1000            0.1            0.1              0 \n"
        "INFO: Particle insertion ins: inserted 500 particle templates (mass 5.0e-03) at step 1201\n"
        "    2000     1500            0.1            0.1            0.7 \n"
        "Loop time of 0.7 on 1 procs for 1000 steps with 1500 atoms, finish time Tue Dec 22 15:21:21 2026\n"
        "    Step    Atoms             kt             kr            CPU \n"
        "    2000     1500            0.1            0.1              0 \n"
        "    3000     1500          1e-10          1e-10            0.8 \n"
        "Loop time of 0.8 on 1 procs for 1000 steps with 1500 atoms, finish time Tue Dec 22 15:21:22 2026\n";
    if (!settled) return log;
    log +=
        "GRANARY_SETTLED step 3000 time 0.03 atoms 1500 kepp 1e-10\n"
        "    Step    Atoms             kt             kr            CPU \n"
        "    3000     1500          1e-10          1e-10              0 \n"
        "    4000     1000            0.1            0.1            0.6 \n"
        "Loop time of 0.6 on 1 procs for 1000 steps with 1000 atoms, finish time Tue Dec 22 15:21:23 2026\n"
        "    Step    Atoms             kt             kr            CPU \n"
        "    4000     1000            0.1            0.1              0 \n"
        "    5000        0              0              0            0.3 \n"
        "Loop time of 0.3 on 1 procs for 1000 steps with 0 atoms, finish time Tue Dec 22 15:21:24 2026\n"
        "GRANARY_DONE step 5000 time 0.05 atoms 0\n";
    return log;
}

// cpu_trace.py's samples of that log: CPU seconds 1.0, 1.7 and 2.5 when the last chunk of the
// fill, the settle and the discharge appeared.
std::string cpu_trace(const std::string& log) {
    std::ostringstream t;
    std::size_t from = 0;
    int k = 0;
    const double cpu_at_chunk[] = {0.4, 1.0, 1.7, 2.1, 2.5};
    for (std::size_t at; (at = log.find("Loop time", from)) != std::string::npos; from = at + 1, ++k) {
        const std::size_t end = log.find('\n', at) + 1;
        t << 0.1 * k << " " << cpu_at_chunk[k] - 0.05 << " " << end - 1 << "\n";   // just before the line ends
        t << 0.1 * k + 0.05 << " " << cpu_at_chunk[k] << " " << end << "\n";
    }
    t << "# end 3.0 2.6 0\n";
    return t.str();
}

TEST(WholeRunScript, LiggghtsChunksAndGranaryReportsAddUpPerPhase) {
    if (!have_python()) GTEST_SKIP() << "python3 is not installed: the bench scripts cannot run";
    const Scratch s("granary_whole_run");
    fs::create_directories(s.dir / "liggghts");
    fs::create_directories(s.dir / "granary");
    const std::string log = liggghts_log();
    const std::string log_path = s.write("liggghts/log.liggghts", log);
    s.write("liggghts/cpu.trace", cpu_trace(log));
    std::string dat = "t_s out_coarse_kg out_fines_kg n_coarse n_fines atoms\n";
    for (int i = 0; i <= 20; ++i) dat += std::to_string(0.01 * i) + " " + std::to_string(0.0016 * i) + " " + std::to_string(0.0004 * i) + " 0 0 0\n";
    s.write("liggghts/discharge.dat", dat);   // 0.2 kg/s

    nlohmann::json run;
    run["phases"] = {
        {{"phase", "fill"}, {"wall_seconds", 0.2}, {"cpu_seconds", 0.1}, {"steps", 1400}, {"simulated_s", 0.014}, {"particle_steps", 1.4e6}, {"particles_at_end", 1500}},
        {{"phase", "settle"}, {"wall_seconds", 0.4}, {"cpu_seconds", 0.3}, {"steps", 1600}, {"simulated_s", 0.016}, {"particle_steps", 2.4e6}, {"particles_at_end", 1500}},
        {{"phase", "discharge"}, {"wall_seconds", 0.5}, {"cpu_seconds", 0.45}, {"steps", 2000}, {"simulated_s", 0.02}, {"particle_steps", 1.75e6}, {"particles_at_end", 0}},
        {{"phase", "done"}, {"wall_seconds", 0.0}, {"cpu_seconds", 0.0}, {"steps", 0}, {"simulated_s", 0.0}, {"particle_steps", 0.0}, {"particles_at_end", 0}}};
    run["result"]["fill"] = {{{"achieved_kg", 0.008}}, {{"achieved_kg", 0.002}}};
    for (int i = 0; i <= 20; ++i)
        run["result"]["series"].push_back({{"time_s", 0.01 * i}, {"discharged_kg", {0.0008 * i, 0.0002 * i}}});   // 0.1 kg/s
    const std::string run_path = s.write("granary/run.json", run.dump());
    s.write("granary/cpu.trace", "0.1 0.1 10\n# end 1.25 1.0 0\n");

    const std::string out = (s.dir / "out.json").string();
    std::string err;
    ASSERT_EQ(run_script("bench/liggghts/whole_run.py", "--liggghts " + log_path + " --granary " + run_path + " --json " + out, s, &err), 0) << err;
    const nlohmann::json j = read_json(out);
    const auto& ph = j["phases"];
    // LIGGGHTS: chunks 1-2 fill (the last insertion in chunk 2), 3 settle, 4-5 discharge;
    // particle-steps from the mean of each chunk's counts at its start and end.
    EXPECT_EQ(ph["fill"]["liggghts"]["steps"], 2000);
    EXPECT_NEAR(ph["fill"]["liggghts"]["wall_s"].get<double>(), 1.2, 1e-12);
    EXPECT_NEAR(ph["fill"]["liggghts"]["particle_steps"].get<double>(), 1000 * 500.0 + 1000 * 1250.0, 1e-6);
    EXPECT_EQ(ph["settle"]["liggghts"]["steps"], 1000);
    EXPECT_NEAR(ph["settle"]["liggghts"]["particle_steps"].get<double>(), 1.5e6, 1e-6);
    EXPECT_EQ(ph["discharge"]["liggghts"]["steps"], 2000);
    EXPECT_NEAR(ph["discharge"]["liggghts"]["wall_s"].get<double>(), 0.9, 1e-12);
    EXPECT_NEAR(ph["discharge"]["liggghts"]["particle_steps"].get<double>(), 1.25e6 + 0.5e6, 1e-6);
    EXPECT_EQ(ph["total"]["liggghts"]["steps"], 5000);
    // CPU seconds: at the first trace sample that covers each phase's last Loop line.
    EXPECT_NEAR(ph["fill"]["liggghts"]["cpu_s"].get<double>(), 1.0, 1e-9);
    EXPECT_NEAR(ph["settle"]["liggghts"]["cpu_s"].get<double>(), 0.7, 1e-9);
    EXPECT_NEAR(ph["discharge"]["liggghts"]["cpu_s"].get<double>(), 0.8, 1e-9);
    // Granary: its phases as reported ("done" with no steps dropped); the ratios.
    EXPECT_EQ(ph["total"]["granary"]["steps"], 5000);
    EXPECT_NEAR(ph["fill+settle"]["granary"]["wall_s"].get<double>(), 0.6, 1e-12);
    EXPECT_NEAR(ph["discharge"]["ratio_wall"].get<double>(), (1.75e6 / 0.5) / (1.75e6 / 0.9), 1e-9);
    EXPECT_NEAR(ph["discharge"]["ratio_cpu"].get<double>(), (1.75e6 / 0.45) / (1.75e6 / 0.8), 1e-9);
    EXPECT_NEAR(ph["whole process"]["ratio_wall"].get<double>(), 3.0 / 1.25, 1e-9);
    EXPECT_NEAR(ph["whole process"]["ratio_cpu"].get<double>(), 2.6 / 1.0, 1e-9);
    EXPECT_NEAR(j["granary_flow_kg_s"][0].get<double>(), 0.1, 1e-9);
    EXPECT_NEAR(j["liggghts_flow_kg_s"].get<double>(), 0.2, 1e-9);
}

TEST(WholeRunScript, AnUnfinishedLiggghtsRunIsRefusedWithTheReason) {
    if (!have_python()) GTEST_SKIP() << "python3 is not installed: the bench scripts cannot run";
    const Scratch s("granary_whole_run_bad");
    const std::string log_path = s.write("log.liggghts", liggghts_log(/*settled=*/false));
    const std::string run_path = s.write("run.json", R"({"phases": []})");
    std::string err;
    EXPECT_NE(run_script("bench/liggghts/whole_run.py", "--liggghts " + log_path + " --granary " + run_path, s, &err), 0);
    EXPECT_NE(err.find("no GRANARY_SETTLED"), std::string::npos) << err;
}

// A profile line per (thread, symbol): samples of 1 ms.
std::string profile(const std::string& rows) { return "# period_s 0.001\n# tid\tdso\tsymbol\tsamples\n" + rows; }

TEST(ScalingModelScript, SerialFractionsFromTwoThreadsPredictAmdahlSpeedUps) {
    if (!have_python()) GTEST_SKIP() << "python3 is not installed: the bench scripts cannot run";
    const Scratch s("granary_scaling_model");
    const std::string bin = "/b/bench_settled_bed";
    // One thread: pair 800 ms, drift 200 ms. Two threads: pair 400 + 400 (s = 0), drift all on
    // thread 0 (200 ms, s = 1), thread 1 waiting meanwhile; start-up ("main") left out.
    const std::string one = s.write("one.tsv", profile("100\t" + bin + "\tgranary::dem::System::pair_forces_lane_avx2<granary::dem::Epsd2Rolling>\t800\n"
                                                       "100\t" + bin + "\tgranary::dem::System::drift_chunk\t200\n"
                                                       "100\t" + bin + "\tmain\t500\n"));
    const std::string two = s.write("two.tsv", profile("200\t" + bin + "\tgranary::dem::System::pair_forces_lane_avx2<granary::dem::Epsd2Rolling>\t400\n"
                                                       "200\t" + bin + "\tgranary::dem::System::drift_chunk\t200\n"
                                                       "201\t" + bin + "\tgranary::dem::System::pair_forces_lane_avx2<granary::dem::Epsd2Rolling>\t400\n"
                                                       "201\t/usr/lib/libgomp.so.1\t[unknown]\t200\n"));
    const std::string out = (s.dir / "model.json").string();
    std::string err;
    ASSERT_EQ(run_script("bench/scaling_model.py", "model --one " + one + " --two " + two + " --threads 4,16 --speedup-two 1.6 --json " + out, s, &err), 0) << err;
    const nlohmann::json j = read_json(out);
    EXPECT_NEAR(j["one"]["pair"].get<double>(), 0.8, 1e-9);
    EXPECT_NEAR(j["model"]["serial"]["pair"].get<double>(), 0.0, 1e-9);
    EXPECT_NEAR(j["model"]["serial"]["drift"].get<double>(), 1.0, 1e-9);
    EXPECT_NEAR(j["model"]["serial_fraction"].get<double>(), 0.2, 1e-9);
    // Amdahl with s = 0.2: 1 / (0.2 + 0.8 / P).
    EXPECT_NEAR(j["predicted"]["4"]["amdahl"].get<double>(), 1.0 / (0.2 + 0.8 / 4), 1e-9);
    EXPECT_NEAR(j["predicted"]["16"]["amdahl"].get<double>(), 1.0 / (0.2 + 0.8 / 16), 1e-9);
    // The given 2-thread speed-up 1.6 leaves T1 / 1.6 - T2 = 0.625 - 0.6 s of residual, added
    // once or (P - 1) times.
    EXPECT_NEAR(j["model"]["residual_s"].get<double>(), 0.025, 1e-9);
    EXPECT_NEAR(j["predicted"]["4"]["residual_held"].get<double>(), 1.0 / (0.2 + 0.8 / 4 + 0.025), 1e-9);
    EXPECT_NEAR(j["predicted"]["4"]["with_residual"].get<double>(), 1.0 / (0.2 + 0.8 / 4 + 3 * 0.025), 1e-9);
}

TEST(ScalingModelScript, BadArgumentsAreRefusedNamingTheOption) {
    if (!have_python()) GTEST_SKIP() << "python3 is not installed: the bench scripts cannot run";
    const Scratch s("granary_scaling_model_bad");
    const std::string p = s.write("p.tsv", profile("1\t/b\tmain\t1\n"));
    std::string err;
    EXPECT_NE(run_script("bench/scaling_model.py", "model --one " + p + " --two " + p + " --threads 4,x", s, &err), 0);
    EXPECT_NE(err.find("--threads"), std::string::npos) << err;
    EXPECT_NE(run_script("bench/scaling_model.py", "model --one " + p + " --two " + p + " --speedup-two 3", s, &err), 0);
    EXPECT_NE(err.find("--speedup-two"), std::string::npos) << err;
    EXPECT_NE(run_script("bench/scaling_model.py", "model --one " + p, s, &err), 0);
    EXPECT_NE(err.find("--two"), std::string::npos) << err;
    const std::string no_period = s.write("q.tsv", "1\t/b\tmain\t1\n");
    EXPECT_NE(run_script("bench/scaling_model.py", "model --one " + no_period + " --two " + p, s, &err), 0);
    EXPECT_NE(err.find("period_s"), std::string::npos) << err;
}

// vs_liggghts.sh's run directories in miniature: 1000 steps (0.01 s) from 0.1 s after the stopper
// went, 1000 particles, one repeat on 1 and on 2 cores; both codes discharge 0.1 kg/s.
struct VsRuns {
    double liggghts_wall_s, granary_wall_s, granary_peak_kb;
};
void write_vs_runs(const Scratch& s, const std::map<std::string, VsRuns>& by_cores) {
    s.write("case.json", R"({"name": "mini", "run": {"time_step_s": 1e-5}})");
    for (const auto& [p, runs] : by_cores) {
        const std::string l = "liggghts_np" + p + "_r1/", g = "granary_t" + p + "_r1/";
        fs::create_directories(s.dir / l);
        fs::create_directories(s.dir / g);
        s.write(l + "log.liggghts", "  1000 atoms\nLoop time of " + std::to_string(runs.liggghts_wall_s) + " on " + p +
                                        " procs for 1000 steps with 990 atoms\n");
        std::string dat = "t_s out_coarse_kg out_fines_kg\n";
        nlohmann::json run;
        run["discharge"] = {{"wall_seconds", runs.granary_wall_s}, {"steps", 1000}, {"particles_at_start", 1000}};
        for (int i = 0; i <= 10; ++i) {
            dat += std::to_string(0.001 * i) + " " + std::to_string(0.00008 * i) + " " + std::to_string(0.00002 * i) + "\n";
            run["result"]["series"].push_back({{"time_s", 0.1 + 0.001 * i}, {"discharged_kg", {0.00008 * i, 0.00002 * i}}});
        }
        s.write(l + "discharge.dat", dat);
        s.write(g + "run.json", run.dump());
        s.write(l + "peak.json", R"({"peak_rss_sum_kb": 50000, "wall_s": 1, "cpu_s": 1})");
        s.write(g + "peak.json", nlohmann::json({{"peak_rss_sum_kb", runs.granary_peak_kb}, {"wall_s", 1}, {"cpu_s", 1}}).dump());
        s.write(l + "loadavg", "1.0\n");
        s.write(g + "loadavg", "1.0\n");
    }
}

std::string read_text(const fs::path& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

TEST(VsReportScript, EachFigureIsPrintedWithItsTargetAndWhetherItIsMet) {
    if (!have_python()) GTEST_SKIP() << "python3 is not installed: the bench scripts cannot run";
    const Scratch s("granary_vs_report");
    // 1 core: 5x LIGGGHTS, 0.9 KB per particle; 2 cores: 4x, 1.1 KB; 1 -> 2: 2 / 1.25 = 1.6.
    write_vs_runs(s, {{"1", {10.0, 2.0, 900}}, {"2", {5.0, 1.25, 1100}}});
    std::string err;
    ASSERT_EQ(run_script("bench/liggghts/vs_report.py", s.dir.string() + " 0.01 '1 2' 1 0.1", s, &err), 0) << err;
    const std::string out = read_text(s.dir / "stdout.txt");
    EXPECT_NE(out.find("P=1  Granary / LIGGGHTS p-steps/s 5.00 (target >= 4: met)"), std::string::npos) << out;
    EXPECT_NE(out.find("P=2  Granary / LIGGGHTS p-steps/s 4.00 (target >= 3.6: met)"), std::string::npos) << out;
    EXPECT_NE(out.find("P=1  Granary peak memory 0.90 KB per particle (target <= 1: met)"), std::string::npos) << out;
    EXPECT_NE(out.find("P=2  Granary peak memory 1.10 KB per particle (target <= 1: not met)"), std::string::npos) << out;
    EXPECT_NE(out.find("Granary 1 -> 2 speed-up 1.60 (target >= 1.9: not met)"), std::string::npos) << out;
    EXPECT_NE(out.find("P=1  flow rates 0.1000 vs 0.1000 kg/s"), std::string::npos) << out;
    EXPECT_NE(out.find("0.0 % (target |difference| <= 5 %: met)"), std::string::npos) << out;
    EXPECT_NE(out.find("(median 5.00) (target >= 4: met)"), std::string::npos) << out;   // paired, repeat by repeat
    EXPECT_NE(out.find("(median 1.60) (target >= 1.9: not met)"), std::string::npos) << out;
}

TEST(VsReportScript, ACoreCountWithoutATargetGetsItsRatioAlone) {
    if (!have_python()) GTEST_SKIP() << "python3 is not installed: the bench scripts cannot run";
    const Scratch s("granary_vs_report_4");
    write_vs_runs(s, {{"4", {4.0, 1.0, 900}}});
    std::string err;
    ASSERT_EQ(run_script("bench/liggghts/vs_report.py", s.dir.string() + " 0.01 4 1 0.1", s, &err), 0) << err;
    const std::string out = read_text(s.dir / "stdout.txt");
    EXPECT_NE(out.find("P=4  Granary / LIGGGHTS p-steps/s 4.00\n"), std::string::npos) << out;
}

}  // namespace
