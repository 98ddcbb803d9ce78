// The strict JSON reader: every refusal names the field's JSON pointer and the reason.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "analysis/field_table.hpp"
#include "data_error_field.hpp"

using namespace granary::analysis;
using granary::analysis::test::data_error_text;
using nlohmann::json;

namespace {

struct Probe {
    double length_m = 1.0;
    int count = 1;
    struct Inner {
        bool on = false;
    } inner;
};

const Codec<Probe>& probe_codec() {
    static const Codec<Probe> codec(Table<Probe>{
        field<Probe>("/length_m", GRANARY_AT(length_m), positive()),
        field<Probe>("/count", GRANARY_AT(count), between(1, 3)),
        field<Probe>("/inner/on", GRANARY_AT(inner.on))});
    return codec;
}

}  // namespace

TEST(ObjectReader, ReadsTypedValuesAndRefusesEachMistakeByPointer) {
    const json body = json::parse(R"({"name": "a", "n": 3, "x": 1.5, "flag": true, "sub": {}, "gone": null})");
    ObjectReader r(body, "/request");
    EXPECT_EQ(r.string("name"), "a");
    EXPECT_EQ(r.integer("n"), 3);
    EXPECT_DOUBLE_EQ(r.number("x"), 1.5);
    EXPECT_TRUE(r.boolean("flag"));
    EXPECT_TRUE(r.object("sub").empty());
    EXPECT_FALSE(r.optional_number("gone"));
    EXPECT_FALSE(r.optional_string("absent"));
    EXPECT_NO_THROW(r.finish());

    EXPECT_EQ(data_error_text([&] { ObjectReader(body, "/request").integer("x"); }), "/request/x: must be an integer");
    EXPECT_EQ(data_error_text([&] { ObjectReader(body, "").string("n"); }), "/n: must be a string");
    EXPECT_EQ(data_error_text([&] { ObjectReader(body, "").number("gone"); }), "/gone: required");
    EXPECT_EQ(data_error_text([&] { ObjectReader(body, "").boolean("name"); }), "/name: must be true or false");
    EXPECT_EQ(data_error_text([&] { ObjectReader(body, "").object("name"); }), "/name: must be an object");
    EXPECT_EQ(data_error_text([&] { ObjectReader(body, "").string("name", 0); }), "/name: longer than 0 characters");
    EXPECT_EQ(data_error_text([&] { ObjectReader(body, "").number("x", interval(0, 1, false, false)); }),
              "/x: 1.5 is outside [0, 1]");
    EXPECT_EQ(data_error_text([&] { ObjectReader(json::array(), "/list"); }), "/list: must be an object");
}

TEST(ObjectReader, FinishRefusesTheFirstKeyNotRead) {
    const json body = json::parse(R"({"known": 1, "a/b": 2})");
    ObjectReader r(body, "");
    r.integer("known");
    EXPECT_EQ(data_error_text([&] { r.finish(); }), "/a~1b: unknown field");
}

TEST(ObjectReader, RefusesIntegersBeyondTheSignedRange) {
    const json body = json::parse(R"({"big": 18446744073709551615})");
    EXPECT_EQ(data_error_text([&] { ObjectReader(body, "").integer("big"); }), "/big: integer too large");
}

TEST(FieldTable, ReadsNestedFieldsAndNamesTheRefusedOneByPointer) {
    Probe p;
    probe_codec().read(json::parse(R"({"length_m": 2, "inner": {"on": true}})"), "", p, kCheckedInput);
    EXPECT_DOUBLE_EQ(p.length_m, 2.0);
    EXPECT_EQ(p.count, 1) << "a field left out keeps its value";
    EXPECT_TRUE(p.inner.on);

    auto read = [](const char* text) {
        return data_error_text([&] {
            Probe q;
            probe_codec().read(json::parse(text), "/cases/0", q, kCheckedInput);
        });
    };
    EXPECT_EQ(read(R"({"length_m": -1})"), "/cases/0/length_m: must be > 0 (got -1)");
    EXPECT_EQ(read(R"({"count": 4})"), "/cases/0/count: must lie in [1, 3] (got 4)");
    EXPECT_EQ(read(R"({"inner": {"off": true}})"), "/cases/0/inner/off: unknown field");
    EXPECT_EQ(read(R"({"inner": 1})"), "/cases/0/inner: must be an object");
}

TEST(FieldTable, CompletePayloadMustCarryEveryFieldAndSkipsRangeChecks) {
    const json written = probe_codec().write(Probe{.length_m = -5.0, .count = 9, .inner = {true}});
    Probe back;
    probe_codec().read(written, "", back, kCompletePayload);
    EXPECT_DOUBLE_EQ(back.length_m, -5.0);
    EXPECT_EQ(back.count, 9);

    json partial = written;
    partial["inner"].erase("on");
    EXPECT_EQ(data_error_text([&] {
                  Probe q;
                  probe_codec().read(partial, "", q, kCompletePayload);
              }),
              "/inner/on: missing");
}
