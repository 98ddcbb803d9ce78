// The web page granary-server serves at "/" (server/web, compiled in) and the two JSON views it
// draws from: a study's matrix and a job's series. The page itself is tested in a browser by
// tests/web/test_web_page.py.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>

#include "support/fake_runner.hpp"
#include "support/http_worker.hpp"
#include "support/in_process_server.hpp"

namespace granary::server {
namespace {

using testing::InProcessServer;
using testing::TempDir;
using testing::body_json;
using nlohmann::json;

class WebPageTest : public ::testing::Test {
protected:
    WebPageTest() : server_(dir_.file("web.db")) {}

    std::int64_t submit(const std::string& text) {
        auto res = server_.writer().Post("/api/studies", text, "application/json");
        EXPECT_TRUE(res && res->status == 201) << (res ? res->body : "no reply");
        return body_json(res)["id"].get<std::int64_t>();
    }
    void run_all_jobs() { testing::run_all_jobs_over_http(server_, dir_.file("ckpt")); }
    // A view of no such thing is 404; one by a malformed id is 400 naming the id's field.
    void expect_ids_checked(const std::string& unknown, const std::string& malformed, const std::string& field) {
        auto none = server_.reader().Get(unknown);
        ASSERT_TRUE(none);
        EXPECT_EQ(none->status, 404) << unknown;
        auto bad = server_.reader().Get(malformed);
        ASSERT_TRUE(bad);
        EXPECT_EQ(bad->status, 400) << malformed;
        EXPECT_EQ(body_json(bad)["error"]["field"], field);
    }

    TempDir dir_;
    InProcessServer server_;
};

TEST_F(WebPageTest, RootServesThePageWithItsContentTypeAndContentSecurityPolicy) {
    auto page = server_.reader().Get("/");
    ASSERT_TRUE(page);
    ASSERT_EQ(page->status, 200) << page->body;
    EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
    const std::string csp = page->get_header_value("Content-Security-Policy");
    EXPECT_NE(csp.find("default-src 'none'"), std::string::npos) << csp;
    EXPECT_NE(csp.find("script-src 'self'"), std::string::npos) << csp;
    EXPECT_EQ(csp.find("unsafe-inline"), std::string::npos) << csp;
    EXPECT_EQ(page->get_header_value("X-Content-Type-Options"), "nosniff");
    EXPECT_NE(page->body.find("<script src=\"/app.js\""), std::string::npos);

    for (auto [path, type] : {std::pair{"/index.html", "text/html; charset=utf-8"},
                              std::pair{"/app.js", "text/javascript; charset=utf-8"},
                              std::pair{"/style.css", "text/css; charset=utf-8"}}) {
        auto res = server_.reader().Get(path);
        ASSERT_TRUE(res) << path;
        EXPECT_EQ(res->status, 200) << path;
        EXPECT_EQ(res->get_header_value("Content-Type"), type) << path;
        EXPECT_FALSE(res->get_header_value("Content-Security-Policy").empty()) << path;
    }
}

TEST_F(WebPageTest, PageFilesAreTheSourcesAsCompiledInNotReadFromDisk) {
    // Byte for byte the files in server/web, served from memory: the test's working directory
    // holds no such files.
    for (const char* name : {"index.html", "app.js", "style.css"}) {
        auto res = server_.reader().Get(std::string("/") + name);
        ASSERT_TRUE(res) << name;
        EXPECT_EQ(res->body, testing::read_text(std::string(GRANARY_SOURCE_DIR) + "/server/web/" + name)) << name;
    }
}

TEST_F(WebPageTest, UnknownPageFileIsA404NamingThePath) {
    for (const char* path : {"/nope.js", "/app.js.bak", "/../server/web/app.js", "/index.htm"}) {
        auto res = server_.reader().Get(path);
        ASSERT_TRUE(res) << path;
        EXPECT_EQ(res->status, 404) << path << " " << res->body;
        EXPECT_EQ(body_json(res)["error"]["field"], "path") << path;
    }
}

TEST_F(WebPageTest, PostToThePageNeedsTheTokenLikeAnyWrite) {
    auto res = server_.reader().Post("/", "x", "text/plain");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 401);
    EXPECT_EQ(body_json(res)["error"]["field"], "Authorization");
}

TEST_F(WebPageTest, StudyMatrixListsEachCaseOnceWithItsValueOfEveryAxis) {
    json study = testing::small_study_json("grid", 2);   // DR 2.16, 3 x fines 0.1, 0.3
    study["matrix"]["/contact/coarse_hopper/rolling_friction"] = {0.6, 0.8};
    auto id = submit(study.dump());
    auto res = server_.reader().Get("/api/studies/" + std::to_string(id) + "/matrix");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    json m = body_json(res);
    EXPECT_EQ(m["axes"], json({"/particles/diameter_ratio", "/particles/fines_fraction",
                               "/contact/coarse_hopper/rolling_friction"}));
    ASSERT_EQ(m["cases"].size(), 8u) << m.dump();   // 2 x 2 x 2 points; replicates share one row
    EXPECT_EQ(m["cases"][0]["values"], json({2.16, 0.1, 0.6}));
    EXPECT_EQ(m["cases"][1]["values"], json({2.16, 0.1, 0.8}));
    EXPECT_EQ(m["cases"][7]["values"], json({3, 0.3, 0.8}));
    // The names carry the same values the columns show.
    EXPECT_EQ(m["cases"][7]["case"].get<std::string>().rfind("dr3_f0.30", 0), 0u) << m["cases"][7];

    expect_ids_checked("/api/studies/99/matrix", "/api/studies/x/matrix", "study_id");
}

TEST_F(WebPageTest, StudyWithoutMatrixHasNoAxes) {
    json study = testing::small_study_json("single", 1);
    study.erase("matrix");
    auto res = server_.reader().Get("/api/studies/" + std::to_string(submit(study.dump())) + "/matrix");
    ASSERT_TRUE(res);
    json m = body_json(res);
    EXPECT_TRUE(m["axes"].empty());
    ASSERT_EQ(m["cases"].size(), 1u);
    EXPECT_TRUE(m["cases"][0]["values"].empty());
}

TEST_F(WebPageTest, JobSeriesIsAConflictNamingTheStateUntilTheJobIsDone) {
    submit(testing::small_study("pending", 1));
    auto res = server_.reader().Get("/api/jobs/1/series");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 409) << res->body;
    EXPECT_EQ(body_json(res)["error"]["field"], "state");
    EXPECT_NE(body_json(res)["error"]["reason"].get<std::string>().find("queued"), std::string::npos);
    expect_ids_checked("/api/jobs/42/series", "/api/jobs/0/series", "job_id");
}

TEST_F(WebPageTest, DoneJobSeriesMatchesItsTimeSeriesCsvAndCarriesTheSegregationCurve) {
    submit(testing::small_study("done", 1));
    run_all_jobs();
    auto res = server_.reader().Get("/api/jobs/1/series");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    json s = body_json(res);
    EXPECT_EQ(s["job_id"], 1);
    ASSERT_FALSE(s["time_s"].empty());
    ASSERT_EQ(s["discharged_kg"].size(), s["time_s"].size());
    ASSERT_EQ(s["inside_kg"].size(), s["time_s"].size());
    ASSERT_EQ(s["discharged_kg_by_species"].size(), s["species"].size());
    EXPECT_FALSE(s["segregation"].empty());
    EXPECT_TRUE(s["segregation"][0]["fines_ratio"].is_number());
    EXPECT_TRUE(s["flow"]["rate_kg_s"].is_number());

    // The same numbers as the CSV route, row by row (which prints 10 significant digits).
    auto near = [](const std::string& cell, const json& v) {
        return std::abs(std::stod(cell) - v.get<double>()) <= 1e-9 * std::abs(v.get<double>()) + 1e-15;
    };
    auto csv = server_.reader().Get("/api/jobs/1/timeseries.csv");
    ASSERT_TRUE(csv);
    std::istringstream lines(csv->body);
    auto split = [](const std::string& row) {
        std::vector<std::string> cells;
        std::istringstream in(row);
        for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
        return cells;
    };
    std::string line;
    std::getline(lines, line);   // header: the long format's key columns come first
    const std::vector<std::string> header = split(line);
    auto column = [&](const std::string& name) {
        auto it = std::find(header.begin(), header.end(), name);
        EXPECT_NE(it, header.end()) << name << " in " << line;
        return static_cast<std::size_t>(it - header.begin());
    };
    const std::size_t t = column("time_s"), discharged = column("discharged_kg"), inside = column("inside_kg");
    for (std::size_t i = 0; std::getline(lines, line); ++i) {
        ASSERT_LT(i, s["time_s"].size());
        const std::vector<std::string> cells = split(line);
        ASSERT_GT(cells.size(), std::max({t, discharged, inside})) << line;
        EXPECT_TRUE(near(cells[t], s["time_s"][i])) << line;
        EXPECT_TRUE(near(cells[discharged], s["discharged_kg"][i])) << line;
        EXPECT_TRUE(near(cells[inside], s["inside_kg"][i])) << line;
    }
}

}  // namespace
}  // namespace granary::server
