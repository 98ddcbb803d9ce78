// The study's result files: results.csv, segregation.csv and time series in long format, and the
// plots (SVG, their data as CSV, PNG) following the study's axes. Jobs run through a local
// worker with the fake runner, so each test takes well under a second.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "common/errors.hpp"
#include "jobs/local_job_source.hpp"
#include "catalog/results_report.hpp"
#include "store/store.hpp"
#include "catalog/study_catalog.hpp"
#include "support/fake_runner.hpp"
#include "support/test_env.hpp"
#include "jobs/worker.hpp"

namespace granary::server {
namespace {

using nlohmann::json;
using testing::TempDir;

// A CSV (RFC 4180, no line breaks inside cells) as rows of cells, header first.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
    std::vector<std::vector<std::string>> rows;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
        std::vector<std::string> cells(1);
        bool quoted = false;
        for (std::size_t i = 0; i < line.size(); ++i) {
            const char c = line[i];
            if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') cells.back() += line[++i];
            else if (c == '"') quoted = !quoted;
            else if (c == ',' && !quoted) cells.emplace_back();
            else cells.back() += c;
        }
        rows.push_back(std::move(cells));
    }
    return rows;
}

// Rows as maps from column name to cell, checking that every row has the header's width.
std::vector<std::map<std::string, std::string>> csv_records(const std::string& text) {
    auto rows = parse_csv(text);
    std::vector<std::map<std::string, std::string>> out;
    EXPECT_FALSE(rows.empty());
    if (rows.empty()) return out;
    for (std::size_t r = 1; r < rows.size(); ++r) {
        EXPECT_EQ(rows[r].size(), rows[0].size()) << "row " << r << " of\n" << text;
        std::map<std::string, std::string> record;
        for (std::size_t k = 0; k < rows[0].size() && k < rows[r].size(); ++k) record[rows[0][k]] = rows[r][k];
        out.push_back(std::move(record));
    }
    return out;
}

std::size_t count(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

// The fake result, with what an older engine reported for a bed too shallow for porosity
// (case names containing "shallow"): no porosity, no bulk density, and a Beverloo figure of 0.
silo::SiloResult fake_result(const silo::SiloCase& c, const silo::RunHooks&) {
    silo::SiloResult r = testing::FakeRunner::result_for(c, c.run.seed);
    if (c.name.find("shallow") != std::string::npos) {
        r.porosity = NAN;
        r.bulk_density_kg_m3 = NAN;
        r.beverloo_kg_s = 0.0;
    }
    r.wall_seconds = 1.5;
    return r;
}

class ResultTables : public ::testing::Test {
protected:
    ResultTables() : store_(dir_.file("r.db")) {}

    std::int64_t submit(const json& study) {
        return StudyCatalog(store_).submit({study.dump(), "s.json", std::nullopt}, SubmitPolicy{})["id"].get<std::int64_t>();
    }
    void run_all() {
        QueueConfig queue;
        LocalJobSource source(dir_.file("r.db"), queue);
        WorkerOptions o;
        o.checkpoint_dir = checkpoint_dir_for(dir_.file("r.db"));
        o.idle_poll_s = 0.02;
        o.exit_when_drained = true;
        o.log = [](const std::string&) {};
        std::atomic<bool> stop{false};
        Worker(source, fake_result, {"w", "h", "v"}, o, stop).run();
    }
    ResultsReport report(std::int64_t id) { return ResultsReport::load(store_, id); }

    // One case, no matrix: fill and run settings of the small study.
    static json single_case_study(json particles) {
        json study = testing::small_study_json("single", 1);
        study.erase("matrix");
        study["particles"] = std::move(particles);
        return study;
    }

    TempDir dir_;
    Store store_;
};

TEST_F(ResultTables, ResultsCsvHasARowPerCaseAndReplicateAndAMarkedMeanRowPerCase) {
    auto id = submit(testing::small_study_json("s", 2));
    run_all();
    const auto rows = csv_records(report(id).cases_csv());
    ASSERT_EQ(rows.size(), 4u * 3u);   // 4 cases x (2 replicates + their mean)
    EXPECT_EQ(rows[0].at("kind"), "run");
    EXPECT_EQ(rows[0].at("case"), "dr2.16_f0.10");
    EXPECT_EQ(rows[0].at("replicate"), "0");
    EXPECT_EQ(rows[1].at("replicate"), "1");
    EXPECT_EQ(rows[0].at("seed"), "1");
    EXPECT_EQ(rows[1].at("seed"), "2");
    EXPECT_EQ(rows[0].at("diameter_ratio"), "2.16");
    EXPECT_EQ(rows[0].at("fines_fraction"), "0.1");
    EXPECT_EQ(rows[0].at("flow_fit_r_squared"), "0.999");
    EXPECT_EQ(rows[0].at("wall_time_s"), "1.5");
    EXPECT_EQ(rows[0].at("jammed"), "false");
    EXPECT_FALSE(rows[0].at("particles").empty());
    EXPECT_FALSE(rows[0].at("flow_rate_kg_s").empty());
    EXPECT_TRUE(rows[0].at("flow_rate_sample_sd_kg_s").empty());   // one run has no spread

    const auto& mean = rows[2];
    EXPECT_EQ(mean.at("kind"), "mean");
    EXPECT_EQ(mean.at("case"), "dr2.16_f0.10");
    EXPECT_TRUE(mean.at("replicate").empty());
    EXPECT_TRUE(mean.at("seed").empty());
    EXPECT_EQ(mean.at("flow_rate_n"), "2");
    EXPECT_EQ(mean.at("replicates_done"), "2");
    const double a = std::stod(rows[0].at("flow_rate_kg_s")), b = std::stod(rows[1].at("flow_rate_kg_s"));
    EXPECT_NEAR(std::stod(mean.at("flow_rate_kg_s")), (a + b) / 2, 1e-9);
    EXPECT_NEAR(std::stod(mean.at("flow_rate_sample_sd_kg_s")), std::abs(a - b) / std::sqrt(2.0), 1e-9);
}

TEST_F(ResultTables, EveryFileNamesAColumnAfterEachMatrixAxis) {
    json study = testing::small_study_json("axes", 1);
    study["matrix"] = {{"fines_fraction", {0.1, 0.3}}, {"/contact/coarse_hopper/rolling_friction", {0.6, 0.8}}};
    study["particles"]["diameter_ratio"] = 2.16;
    auto id = submit(study);
    run_all();
    ResultsReport r = report(id);
    const auto rows = csv_records(r.cases_csv());
    ASSERT_EQ(rows.size(), 8u);
    EXPECT_EQ(rows[0].at("coarse_hopper.rolling_friction"), "0.6");
    EXPECT_EQ(rows[2].at("coarse_hopper.rolling_friction"), "0.8");
    EXPECT_EQ(rows[2].at("case"), "dr2.16_f0.10_coarse_hopper.rolling_friction0.8");

    const auto seg = csv_records(r.segregation_csv());
    ASSERT_FALSE(seg.empty());
    EXPECT_EQ(seg[0].at("coarse_hopper.rolling_friction"), "0.6");
    EXPECT_EQ(r.to_json()["cases"][1]["axes"]["coarse_hopper.rolling_friction"], 0.8);

    const auto series = csv_records(ResultsReport::timeseries_csv(store_, 2));
    ASSERT_EQ(series.size(), 11u);
    for (const auto& row : series) {
        EXPECT_EQ(row.at("case"), "dr2.16_f0.10_coarse_hopper.rolling_friction0.8");
        EXPECT_EQ(row.at("replicate"), "0");
        EXPECT_EQ(row.at("fines_fraction"), "0.1");
        EXPECT_EQ(row.at("coarse_hopper.rolling_friction"), "0.8");
    }
}

TEST_F(ResultTables, SegregationAndTimeSeriesAreLongFormatAndConcatenate) {
    auto id = submit(testing::small_study_json("s", 2));
    run_all();
    const auto seg = csv_records(report(id).segregation_csv());
    // Per case: 5 samples of each of 2 replicates, and 5 of the mean curve.
    ASSERT_EQ(seg.size(), 4u * 15u);
    EXPECT_EQ(seg[0].at("kind"), "run");
    EXPECT_EQ(seg[0].at("replicate"), "0");
    EXPECT_EQ(seg[5].at("replicate"), "1");
    EXPECT_EQ(seg[10].at("kind"), "mean");
    EXPECT_EQ(seg[10].at("fines_ratio_n"), "2");
    EXPECT_FALSE(seg[10].at("fines_ratio_sample_sd").empty());
    EXPECT_FALSE(seg[0].at("sample_mass_kg").empty());

    // Two jobs' series share one header, and their rows say whose they are.
    const std::string first = ResultsReport::timeseries_csv(store_, 1), second = ResultsReport::timeseries_csv(store_, 4);
    EXPECT_EQ(first.substr(0, first.find('\n')), second.substr(0, second.find('\n')));
    EXPECT_EQ(first.rfind("case,replicate,diameter_ratio,fines_fraction,time_s,discharged_kg,", 0), 0u) << first;
    const auto rows = csv_records(second);
    EXPECT_EQ(rows.front().at("case"), "dr2.16_f0.30");
    EXPECT_EQ(rows.front().at("replicate"), "1");
}

TEST_F(ResultTables, OneSpeciesHasNoDiameterRatioAndNoLimit) {
    auto id = submit(single_case_study({{"fill_mass_kg", 2.28}}));   // fines_fraction 0: one species
    run_all();
    ResultsReport r = report(id);
    const auto rows = csv_records(r.cases_csv());
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_EQ(rows[0].at("case"), "mono");
    for (const auto& row : rows) {
        EXPECT_EQ(row.at("diameter_ratio"), "") << row.at("kind");
        EXPECT_EQ(row.at("arteaga_tuzun_limit"), "") << row.at("kind");
    }
    const json c = r.to_json()["cases"][0];
    EXPECT_TRUE(c["diameter_ratio"].is_null());
    EXPECT_TRUE(c["arteaga_tuzun_limit"].is_null());
    EXPECT_TRUE(StudyCatalog(store_).job(1)["result"]["arteaga_tuzun_limit"].is_null());
}

TEST_F(ResultTables, ABedWithoutPorosityHasNoBeverlooFigure) {
    json study = testing::small_study_json("shallow", 1);
    study.erase("matrix");
    study["particles"] = {{"fill_mass_kg", 2.28}, {"diameter_ratio", 2.16}, {"fines_fraction", 0.1}};
    study["cases"] = {{{"name", "shallow_bed"}}};
    auto id = submit(study);
    run_all();
    ResultsReport r = report(id);
    for (const auto& row : csv_records(r.cases_csv())) {
        EXPECT_EQ(row.at("porosity"), "") << row.at("kind");
        EXPECT_EQ(row.at("beverloo_kg_s"), "") << row.at("kind");
        EXPECT_FALSE(row.at("flow_rate_kg_s").empty());
    }
    EXPECT_TRUE(r.to_json()["cases"][0]["beverloo_kg_s"].is_null());
    EXPECT_TRUE(StudyCatalog(store_).job(1)["result"]["beverloo_kg_s"].is_null());   // `granary job`
    EXPECT_EQ(r.plot(store_, "flowrate", "csv").find("Beverloo"), std::string::npos)
        << r.plot(store_, "flowrate", "csv");
}

// ---- plots ----

// The stroke colour of the first polyline or circle in the series group whose <title> is `name`.
std::string series_colour(const std::string& svg, const std::string& name, bool* dashed = nullptr) {
    const std::size_t group = svg.find("<title>" + name + "</title>");
    if (group == std::string::npos) return "";
    const std::size_t end = svg.find("</g>", group);
    const std::string body = svg.substr(group, end - group);
    if (dashed) *dashed = body.find("stroke-dasharray") != std::string::npos;
    for (const char* key : {"stroke=\"", "fill=\""}) {
        std::size_t at = body.find(std::string("<polyline"));
        if (at == std::string::npos) at = body.find("<circle");
        if (at == std::string::npos) return "";
        at = body.find(key, at);
        if (at == std::string::npos) continue;
        at += std::string(key).size();
        std::string colour = body.substr(at, body.find('"', at) - at);
        if (colour != "white") return colour;
    }
    return "";
}

TEST_F(ResultTables, FlowRatePlotPutsFinesFractionOnXWithALinePerDiameterRatio) {
    auto id = submit(testing::small_study_json("s", 2));
    run_all();
    ResultsReport r = report(id);
    const std::string svg = r.plot(store_, "flowrate", "svg");
    EXPECT_NE(svg.find("fines mass fraction φ"), std::string::npos);
    bool dashed = false;
    const std::string line = series_colour(svg, "DR 2.16");
    EXPECT_FALSE(line.empty()) << svg;
    EXPECT_EQ(series_colour(svg, "Beverloo, DR 2.16", &dashed), line);
    EXPECT_TRUE(dashed);
    EXPECT_EQ(series_colour(svg, "Beverloo, DR 3"), series_colour(svg, "DR 3"));
    EXPECT_NE(series_colour(svg, "DR 3"), line);

    const auto discharge = csv_records(r.plot(store_, "discharge", "csv"));
    ASSERT_EQ(discharge.size(), 8u * 11u);   // a line per job
    EXPECT_EQ(discharge[0].at("series"), "dr2.16_f0.10 r0");
    EXPECT_EQ(discharge[0].count("time_s") + discharge[0].count("discharged_kg"), 2u);

    const auto data = csv_records(r.plot(store_, "flowrate", "csv"));
    ASSERT_EQ(data.size(), 8u);   // 2 lines + 2 Beverloo lines, 2 points each
    EXPECT_EQ(data[0].at("series"), "DR 2.16");
    EXPECT_EQ(data[0].at("fines_fraction"), "0.1");
    EXPECT_FALSE(data[0].at("flow_rate_sample_sd_kg_s").empty());
}

TEST_F(ResultTables, FlowRatePlotFollowsASweptAxisOtherThanFinesFraction) {
    json study = testing::small_study_json("friction", 1);
    study["matrix"] = {{"diameter_ratio", {2.16, 3}}, {"/contact/coarse_hopper/rolling_friction", {0.6, 0.8}}};
    study["particles"]["fines_fraction"] = 0.2;
    auto id = submit(study);
    run_all();
    const std::string svg = report(id).plot(store_, "flowrate", "svg");
    EXPECT_NE(svg.find(">diameter ratio DR<"), std::string::npos) << svg;
    EXPECT_NE(svg.find(">coarse_hopper.rolling_friction 0.6<"), std::string::npos);
    EXPECT_NE(svg.find(">coarse_hopper.rolling_friction 0.8<"), std::string::npos);
    const auto data = csv_records(report(id).plot(store_, "flowrate", "csv"));
    ASSERT_FALSE(data.empty());
    EXPECT_EQ(data[0].count("diameter_ratio"), 1u);
}

TEST_F(ResultTables, OnePointAndOneSpeciesStudiesGetAReadableFlowRatePlot) {
    for (json particles : {json{{"fill_mass_kg", 2.28}},
                           json{{"fill_mass_kg", 2.28}, {"diameter_ratio", 2.16}, {"fines_fraction", 0.1}}}) {
        auto id = submit(single_case_study(particles));
        run_all();
        const std::string svg = report(id).plot(store_, "flowrate", "svg");
        EXPECT_EQ(svg.find("DR 0"), std::string::npos) << svg;
        EXPECT_EQ(svg.find(">-1<"), std::string::npos) << svg;   // no axis -1 .. 1 around a lone x = 0
        EXPECT_EQ(svg.find("no results yet"), std::string::npos);
        const std::string name = particles.contains("diameter_ratio") ? "dr2.16_f0.10" : "mono";
        EXPECT_NE(svg.find(">" + name + "<"), std::string::npos) << "the point is labelled by its case";
        EXPECT_GE(count(svg, "<circle"), 2u) << "the point and its legend marker";
    }
}

TEST_F(ResultTables, CasesTheAxesDoNotTellApartGetAPointEach) {
    // Named cases that differ only outside the axes (as calibration tests do): a point per case.
    json study = testing::small_study_json("named", 1);
    study.erase("matrix");
    study["particles"] = {{"fill_mass_kg", 2.28}, {"diameter_ratio", 3}, {"fines_fraction", 0.3}};
    study["cases"] = {{{"name", "Test1"}}, {{"name", "Test2"}, {"contact", {{"rolling_model", "cdt"}}}},
                      {{"name", "Test3"}, {"particles", {{"fines_fraction", 0.1}}}}};
    auto id = submit(study);
    run_all();
    const std::string svg = report(id).plot(store_, "flowrate", "svg");
    for (const char* name : {">Test1<", ">Test2<", ">Test3<", ">case<"})
        EXPECT_NE(svg.find(name), std::string::npos) << name << "\n" << svg;
    const auto data = csv_records(report(id).plot(store_, "flowrate", "csv"));
    ASSERT_EQ(data.size(), 6u);
    EXPECT_EQ(data[1].at("case"), "Test2");
}

TEST_F(ResultTables, SegregationPlotMarksTheLimitAndDrawsTheEvenLineGreyAndThin) {
    auto id = submit(testing::small_study_json("s", 1));
    run_all();
    const std::string svg = report(id).plot(store_, "segregation", "svg");
    EXPECT_NE(svg.find("4/(4+DR)"), std::string::npos) << svg;
    EXPECT_NE(svg.find("0.65 at DR 2.16"), std::string::npos) << svg;
    EXPECT_NE(svg.find("0.57 at DR 3"), std::string::npos);
    EXPECT_NE(svg.find("stroke=\"#999999\" stroke-width=\"0.80\""), std::string::npos);
    // Real subscripts: F0 is a shifted, smaller tspan, not "phi_F0" text.
    EXPECT_NE(svg.find("φ<tspan dy=\"3.60\" font-size=\"9.00\">F0</tspan>"), std::string::npos) << svg;
    EXPECT_EQ(svg.find("phi_F"), std::string::npos);
}

TEST_F(ResultTables, AFinishedStudyNeverSaysNoResultsYet) {
    auto mono = submit(single_case_study({{"fill_mass_kg", 2.28}}));
    EXPECT_NE(report(mono).plot(store_, "segregation", "svg").find("(no results yet)"), std::string::npos);
    run_all();
    const std::string seg = report(mono).plot(store_, "segregation", "svg");
    EXPECT_EQ(seg.find("no results yet"), std::string::npos) << seg;
    EXPECT_NE(seg.find("one species: no segregation curve"), std::string::npos) << seg;

    json jams = testing::small_study_json("jams", 1);
    jams.erase("matrix");
    jams["cases"] = {{{"name", "jam_a"}, {"particles", {{"diameter_ratio", 2.16}, {"fines_fraction", 0.1}}}}};
    auto jammed = submit(jams);
    run_all();
    const std::string flow = report(jammed).plot(store_, "flowrate", "svg");
    EXPECT_EQ(flow.find("no results yet"), std::string::npos) << flow;
    EXPECT_NE(flow.find("every run jammed or failed"), std::string::npos) << flow;
}

// librsvg and its tree of libraries (about 11 MB resident) are loaded at the first rendering:
// the programs that run jobs do not depend on them.
TEST(PngRendering, NoProgramLinksLibrsvgItLoadsItWhenItRenders) {
    for (const std::string& program : {testing::client_binary(), testing::worker_binary(), testing::server_binary()}) {
        FILE* pipe = popen(("ldd '" + program + "' 2>&1").c_str(), "r");
        ASSERT_TRUE(pipe);
        std::string listed;
        char line[512];
        while (fgets(line, sizeof line, pipe)) listed += line;
        ASSERT_EQ(pclose(pipe), 0) << listed;
        EXPECT_NE(listed.find("libstdc++"), std::string::npos) << listed;  // ldd did list its libraries
        EXPECT_EQ(listed.find("librsvg"), std::string::npos) << program << " links librsvg:\n" << listed;
    }
}

TEST_F(ResultTables, PlotsComeAsPngAndTheFormatIsChecked) {
    auto id = submit(testing::small_study_json("s", 1));
    run_all();
    ResultsReport r = report(id);
    const std::string png = r.plot(store_, "segregation", "png");
    ASSERT_GT(png.size(), 1000u);
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    try {
        r.plot(store_, "segregation", "gif");
        ADD_FAILURE() << "gif accepted";
    } catch (const ServiceError& e) {
        EXPECT_EQ(e.field, "format");
    }
}

}  // namespace
}  // namespace granary::server
