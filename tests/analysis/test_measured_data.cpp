#include <string>

#include <gtest/gtest.h>

#include "analysis/measured_data.hpp"
#include "data_error_field.hpp"

using namespace granary::analysis;
using granary::analysis::test::data_error_field;

namespace {

const std::string kHeader = "mixture,dr,fines_fraction,quantity,x,y\n";

const std::string kCsv = kHeader +
                         "A,2.16,0.1,fines_ratio,0.05,1.3\n"
                         "A,2.16,0.1,fines_ratio,0.10,1.2\n"
                         "A,2.16,0.1,flow_rate,0,0.11\n"
                         "A,2.16,0.1,flow_rate,0,0.12\n"
                         "\n"
                         "E,3,0.1,discharged_mass,0,0\n"
                         "E,3,0.1,discharged_mass,1.5,0.16\n"
                         "E,3,0.1,porosity,0,0.44\n";

}  // namespace

TEST(MeasuredCsv, GroupsRowsIntoCasesAndSeries) {
    const MeasuredDataset d = parse_measured_csv(kCsv);
    ASSERT_EQ(d.cases.size(), 2u);
    const MeasuredCase& a = d.cases[0];
    EXPECT_EQ(a.mixture, "A");
    EXPECT_DOUBLE_EQ(a.dr, 2.16);
    EXPECT_DOUBLE_EQ(a.fines_fraction, 0.1);
    ASSERT_NE(a.find(Quantity::FinesRatio), nullptr);
    EXPECT_EQ(a.find(Quantity::FinesRatio)->y, (std::vector<double>{1.3, 1.2}));
    EXPECT_TRUE(a.find(Quantity::FinesRatio)->y_err.empty());
    EXPECT_EQ(a.find(Quantity::FlowRate)->y.size(), 2u);   // repetitions share x = 0
    EXPECT_EQ(a.find(Quantity::Porosity), nullptr);
    EXPECT_EQ(d.cases[1].find(Quantity::DischargedMass)->x, (std::vector<double>{0, 1.5}));
}

TEST(MeasuredCsv, ReadsOptionalErrorColumnAndWindowsLineEndings) {
    const std::string csv = "\xEF\xBB\xBFmixture,dr,fines_fraction,quantity,x,y,y_err\r\n"
                            "B,2.16,0.3,fines_ratio,0.05,1.1,0.1\r\n"
                            "B,2.16,0.3,fines_ratio,0.1,0.9,0.05\r\n"
                            "B,2.16,0.3,flow_rate,0,0.1,\r\n";
    const MeasuredDataset d = parse_measured_csv(csv);
    EXPECT_EQ(d.cases.at(0).find(Quantity::FinesRatio)->y_err, (std::vector<double>{0.1, 0.05}));
    EXPECT_TRUE(d.cases.at(0).find(Quantity::FlowRate)->y_err.empty());
}

struct BadCsv {
    const char* what;
    std::string csv;
    std::string field;
};

class MeasuredCsvRejects : public testing::TestWithParam<BadCsv> {};

TEST_P(MeasuredCsvRejects, NamingLineAndColumn) {
    EXPECT_EQ(data_error_field([] { parse_measured_csv(GetParam().csv); }), GetParam().field) << GetParam().what;
}

INSTANTIATE_TEST_SUITE_P(
    BadInput, MeasuredCsvRejects,
    testing::Values(
        BadCsv{"wrong header", "mixture,dr,fines,quantity,x,y\nA,2,0.1,porosity,0,0.4\n", "line 1"},
        BadCsv{"empty file", "", "line 1"},
        BadCsv{"no data rows", kHeader, "rows"},
        BadCsv{"column count", kHeader + "A,2,0.1,porosity,0\n", "line 2"},
        BadCsv{"non-numeric", kHeader + "A,two,0.1,porosity,0,0.4\n", "line 2, column dr"},
        BadCsv{"trailing junk", kHeader + "A,2,0.1,porosity,0,0.4kg\n", "line 2, column y"},
        BadCsv{"NaN", kHeader + "A,2,0.1,porosity,0,nan\n", "line 2, column y"},
        BadCsv{"infinity", kHeader + "A,2,0.1,flow_rate,0,inf\n", "line 2, column y"},
        BadCsv{"negative mass", kHeader + "A,2,0.1,discharged_mass,1,-0.1\n", "line 2, column y"},
        BadCsv{"negative time", kHeader + "A,2,0.1,discharged_mass,-1,0.1\n", "line 2, column x"},
        BadCsv{"x not increasing",
               kHeader + "A,2,0.1,fines_ratio,0.1,1\nA,2,0.1,porosity,0,0.4\nA,2,0.1,fines_ratio,0.1,1\n",
               "line 4, column x"},
        BadCsv{"M/M0 above 1", kHeader + "A,2,0.1,fines_ratio,1.01,1\n", "line 2, column x"},
        BadCsv{"dr not above 1", kHeader + "A,1,0.1,porosity,0,0.4\n", "line 2, column dr"},
        BadCsv{"fines fraction above 1", kHeader + "A,2,1.1,porosity,0,0.4\n", "line 2, column fines_fraction"},
        BadCsv{"porosity of 1", kHeader + "A,2,0.1,porosity,0,1\n", "line 2, column y"},
        BadCsv{"unknown quantity", kHeader + "A,2,0.1,density,0,700\n", "line 2, column quantity"},
        BadCsv{"empty mixture", kHeader + ",2,0.1,porosity,0,0.4\n", "line 2, column mixture"},
        BadCsv{"mixture changes dr", kHeader + "A,2,0.1,porosity,0,0.4\n\nA,3,0.1,porosity,0,0.4\n",
               "line 4, column dr"},
        BadCsv{"y_err on some rows only",
               "mixture,dr,fines_fraction,quantity,x,y,y_err\nA,2,0.1,fines_ratio,0.1,1,0.1\n"
               "A,2,0.1,fines_ratio,0.2,1,\n",
               "line 3, column y_err"},
        BadCsv{"negative y_err", "mixture,dr,fines_fraction,quantity,x,y,y_err\nA,2,0.1,porosity,0,0.4,-1\n",
               "line 2, column y_err"}));

TEST(MeasuredJson, ReadsTheSameContentAsCsv) {
    const std::string json = R"({"rows": [
        {"mixture": "A", "dr": 2.16, "fines_fraction": 0.1, "quantity": "fines_ratio", "x": 0.05, "y": 1.3},
        {"mixture": "A", "dr": 2.16, "fines_fraction": 0.1, "quantity": "fines_ratio", "x": 0.10, "y": 1.2},
        {"mixture": "A", "dr": 2.16, "fines_fraction": 0.1, "quantity": "flow_rate", "x": 0, "y": 0.11},
        {"mixture": "A", "dr": 2.16, "fines_fraction": 0.1, "quantity": "flow_rate", "x": 0, "y": 0.12},
        {"mixture": "E", "dr": 3, "fines_fraction": 0.1, "quantity": "discharged_mass", "x": 0, "y": 0},
        {"mixture": "E", "dr": 3, "fines_fraction": 0.1, "quantity": "discharged_mass", "x": 1.5, "y": 0.16},
        {"mixture": "E", "dr": 3, "fines_fraction": 0.1, "quantity": "porosity", "x": 0, "y": 0.44}]})";
    EXPECT_EQ(parse_measured_json(json), parse_measured_csv(kCsv));
}

TEST(MeasuredJson, RoundTripsThroughToJson) {
    const MeasuredDataset with_errors = parse_measured_csv(
        "mixture,dr,fines_fraction,quantity,x,y,y_err\nB,2.16,0.3,fines_ratio,0.05,1.1,0.1\n"
        "B,2.16,0.3,fines_ratio,0.1,0.9,0.05\nB,2.16,0.3,porosity,0,0.45,\n");
    for (const MeasuredDataset& d : {parse_measured_csv(kCsv), with_errors})
        EXPECT_EQ(measured_from_json(to_json(d)), d);
    EXPECT_FALSE(to_json(parse_measured_csv(kCsv))["rows"][0].contains("y_err"));
}

TEST(MeasuredJson, RejectsMalformedDocuments) {
    const std::string row = R"("mixture": "A", "dr": 2, "fines_fraction": 0.1, "quantity": "porosity", "x": 0)";
    const auto field = [](const std::string& text) { return data_error_field([&] { parse_measured_json(text); }); };
    EXPECT_EQ(field(R"({"rows": [{)" + row + R"(, "y": 0.4, "colour": "red"}]})"), "/rows/0/colour");
    EXPECT_EQ(field(R"({"rows": [{)" + row + R"(, "y": "0.4"}]})"), "/rows/0/y");
    EXPECT_EQ(field(R"({"rows": [{)" + row + R"(}]})"), "/rows/0/y");
    EXPECT_EQ(field(R"({"rows": [{)" + row + R"(, "y": 0.4}], "notes": ""})"), "/notes");
    EXPECT_EQ(field(R"({"rows": [{)" + row + R"(, "y": 1.4}]})"), "/rows/0/y");
    EXPECT_EQ(field(R"({"rows": [3]})"), "/rows/0");
    EXPECT_EQ(field(R"({"rows": {}})"), "/rows");
    EXPECT_EQ(field("{\"rows\": ["), "/");
}

TEST(MatchCase, FindsTheMixtureByDiameterRatioAndFinesFraction) {
    const MeasuredDataset d = parse_measured_csv(kCsv);
    ASSERT_NE(match_case(d, 3.0, 0.1), nullptr);
    EXPECT_EQ(match_case(d, 3.0, 0.1)->mixture, "E");
    EXPECT_EQ(match_case(d, 2.16 + 1e-9, 0.1)->mixture, "A");
    EXPECT_EQ(match_case(d, 2.16, 0.3), nullptr);
    EXPECT_EQ(match_case(d, 2.17, 0.1), nullptr);
}

TEST(MatchCase, RefusesToChooseBetweenTwoMatchingMixtures) {
    const MeasuredDataset d = parse_measured_csv(kHeader + "A,2,0.1,porosity,0,0.4\nA2,2,0.1,porosity,0,0.41\n");
    EXPECT_EQ(data_error_field([&] { match_case(d, 2, 0.1); }), "dataset");
}

TEST(MeasuredCsv, ReadsQuotedCellsAsRfc4180) {
    const std::string csv = "\"mixture\",\"dr\",\"fines_fraction\",\"quantity\",\"x\",\"y\"\n"
                            "\"A\",\"2.16\",0.1,\"fines_ratio\",0.05,1.3\n"
                            "\"lab \"\"B\"\", wet\",3,0.1,fines_ratio, \"0.1\" ,1.2\n"
                            "\"line\nbreak\",3,0.3,porosity,0,0.44\n"
                            "C,3,0.5,porosity,0,0.45\n";
    const MeasuredDataset d = parse_measured_csv(csv);
    ASSERT_EQ(d.cases.size(), 4u);
    EXPECT_EQ(d.cases[0].mixture, "A");   // not "\"A\""
    EXPECT_DOUBLE_EQ(d.cases[0].dr, 2.16);
    EXPECT_EQ(d.cases[1].mixture, "lab \"B\", wet");
    EXPECT_EQ(d.cases[1].find(Quantity::FinesRatio)->x, (std::vector<double>{0.1}));
    EXPECT_EQ(d.cases[2].mixture, "line\nbreak");
    // A line break inside a cell does not shift the line numbers of later errors.
    EXPECT_EQ(data_error_field([&] { parse_measured_csv(csv + "D,3,0.5,porosity,0,1.5\n"); }), "line 7, column y");
}

TEST(MeasuredCsv, RefusesMalformedQuotingNamingTheLine) {
    EXPECT_EQ(data_error_field([] { parse_measured_csv(kHeader + "A,2.16,0.1,porosity,0,0.4\n\"B,3,0.1\n"); }),
              "line 3");
    EXPECT_EQ(data_error_field([] { parse_measured_csv(kHeader + "\"A\"x,2.16,0.1,porosity,0,0.4\n"); }), "line 2");
    EXPECT_EQ(data_error_field([] { parse_measured_csv(kHeader + "A\"B,2.16,0.1,porosity,0,0.4\n"); }), "line 2");
}
