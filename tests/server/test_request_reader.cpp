// RequestReader: HTTP/1.1 framing read from bytes as they arrive, and each limit enforced at
// the byte where it is passed (so the rest of an oversized request is never stored).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "http/request_reader.hpp"

namespace granary::server::http {
namespace {

using State = RequestReader::State;

// Feeds the text one byte at a time, as the slowest client would send it; returns the bytes used.
std::size_t feed_bytewise(RequestReader& r, const std::string& text) {
    std::size_t used = 0;
    while (used < text.size() && (r.state() == State::head || r.state() == State::body))
        used += r.feed(text.data() + used, 1);
    return used;
}

// Feeds the text in one piece, as a fast client sends it; returns the bytes used.
std::size_t feed_all(RequestReader& r, const std::string& text) { return r.feed(text.data(), text.size()); }

// The reader refused what it was fed, with this status.
void expect_refused(const RequestReader& r, int status) {
    EXPECT_EQ(r.state(), State::failed);
    EXPECT_EQ(r.error_status(), status) << r.error_reason();
}

TEST(RequestReader, ReadsAChunkedRequestByteByByteAndStopsAtTheNextRequest) {
    Limits limits;
    RequestReader r(limits, 1 << 20);
    const std::string request =
        "POST /a%20b/c?x=1&y=hello+world&z HTTP/1.1\r\nHost: h\r\nX-Pad:   spaced value \t\r\n"
        "Transfer-Encoding: chunked\r\n\r\n5;ext=1\r\nhello\r\n6\r\n world\r\n0\r\nTrailer: t\r\n\r\n";
    std::size_t used = feed_bytewise(r, request + "GET / HTTP/1.1\r\n");
    ASSERT_EQ(r.state(), State::complete) << r.error_reason();
    EXPECT_EQ(used, request.size());
    auto& req = r.request();
    EXPECT_EQ(req.method, "POST");
    EXPECT_EQ(req.path, "/a b/c");
    EXPECT_EQ(req.target, "/a%20b/c?x=1&y=hello+world&z");
    EXPECT_EQ(req.get_param_value("x"), "1");
    EXPECT_EQ(req.get_param_value("y"), "hello world");
    EXPECT_TRUE(req.has_param("z"));
    EXPECT_EQ(req.get_header_value("host"), "h");
    EXPECT_EQ(req.get_header_value("X-Pad"), "spaced value");
    EXPECT_EQ(req.body, "hello world");
    EXPECT_TRUE(r.keep_alive());
}

TEST(RequestReader, CompleteRequestsHaveTheBodyAndKeepAliveTheirFramingSays) {
    Limits limits;
    struct Case {
        std::string request, body;
        bool keep_alive;
    };
    for (const Case& k : std::vector<Case>{
             {"POST /x HTTP/1.0\nContent-Length: 3\n\nabc", "abc", false},    // bare line feeds; 1.0 closes
             {"POST /x HTTP/1.1\r\nConnection: close\r\n\r\n", "", false},   // no length: an empty body
         }) {
        SCOPED_TRACE(k.request);
        RequestReader r(limits, 100);
        EXPECT_EQ(feed_all(r, k.request), k.request.size());
        ASSERT_EQ(r.state(), State::complete) << r.error_reason();
        EXPECT_EQ(r.request().body, k.body);
        EXPECT_EQ(r.keep_alive(), k.keep_alive);
    }
}

TEST(RequestReader, ExpectContinueIsReportedOnceTheHeadIsRead) {
    Limits limits;
    RequestReader r(limits, 100);
    std::string head = "POST /x HTTP/1.1\r\nExpect: 100-continue\r\nContent-Length: 2\r\n\r\n";
    feed_all(r, head);
    EXPECT_EQ(r.state(), State::body);
    EXPECT_TRUE(r.expects_continue());
    r.feed("{}", 2);
    EXPECT_EQ(r.state(), State::complete);
}

TEST(RequestReader, TooManyHeaderFieldsFailAtTheFieldOverTheCount) {
    Limits limits;
    limits.max_header_count = 10;
    RequestReader r(limits, 100);
    std::string request = "GET / HTTP/1.1\r\n";
    for (int i = 0; i < 50; ++i) request += "X-" + std::to_string(i) + ": v\r\n";
    std::size_t used = feed_all(r, request);
    expect_refused(r, 431);
    EXPECT_EQ(r.error_field(), "headers");
    EXPECT_EQ(used, request.find("X-10:") + std::string("X-10: v\r\n").size());
}

TEST(RequestReader, AHeaderSectionOverItsBytesFailsBeforeItEnds) {
    Limits limits;
    limits.max_header_bytes = 1024;
    RequestReader r(limits, 100);
    std::string request = "GET / HTTP/1.1\r\nX-Long: " + std::string(4096, 'a');   // no line end yet
    std::size_t used = feed_all(r, request);
    expect_refused(r, 431);
    EXPECT_LE(used, 16 + 1024u);
}

TEST(RequestReader, ARequestLineOverItsLimitGets414) {
    Limits limits;
    limits.max_request_line_bytes = 256;
    RequestReader r(limits, 100);
    std::string request = "GET /" + std::string(1000, 'a');
    feed_all(r, request);
    expect_refused(r, 414);
}

TEST(RequestReader, AChunkOverTheBodyLimitFailsAtItsSizeLineBeforeItsData) {
    Limits limits;
    RequestReader r(limits, 10);
    std::string request = "POST /x HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n8\r\n12345678\r\nb\r\n";
    std::size_t used = feed_all(r, request);
    expect_refused(r, 413);
    EXPECT_EQ(used, request.size());
    EXPECT_TRUE(r.request().body.empty()) << "the refused body was kept";
}

TEST(RequestReader, AContentLengthOverTheLimitFailsAtTheEndOfTheHead) {
    Limits limits;
    RequestReader r(limits, 10);
    std::string head = "POST /x HTTP/1.1\r\nContent-Length: 11\r\n\r\n";
    feed_all(r, head);
    expect_refused(r, 413);
    EXPECT_EQ(r.error_field(), "body");
}

TEST(RequestReader, AmbiguousFramingIsRefused) {
    Limits limits;
    struct Case {
        std::string request;
        int status;
        std::string field;
    };
    std::vector<Case> cases{
        {"POST / HTTP/1.1\r\nContent-Length: 1\r\nTransfer-Encoding: chunked\r\n\r\n", 400, "Transfer-Encoding"},
        {"POST / HTTP/1.1\r\nContent-Length: 1, 2\r\n\r\n", 400, "Content-Length"},
        {"POST / HTTP/1.1\r\nContent-Length: 0x10\r\n\r\n", 400, "Content-Length"},
        {"POST / HTTP/1.1\r\nContent-Length: 99999999999999999999\r\n\r\n", 400, "Content-Length"},
        {"POST / HTTP/1.1\r\nTransfer-Encoding: gzip, chunked\r\n\r\n", 501, "Transfer-Encoding"},
        {"POST / HTTP/1.0\r\nTransfer-Encoding: chunked\r\n\r\n", 400, "Transfer-Encoding"},
        {"POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n5\r\nhelloX\r\n", 400, "body"},
        {"POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n-5\r\n", 400, "body"},
        {"GET / HTTP/1.1\r\nExpect: magic\r\n\r\n", 417, "Expect"},
        {"GET / HTTP/1.1\r\nBad Name: v\r\n\r\n", 400, "headers"},
        {"GET / HTTP/1.1\r\nX: a\rb\r\n\r\n", 400, "headers"},
        {"GET / HTTP/1.1\r\nX: a\x01\r\n\r\n", 400, "X"},
        {"GET /%zz HTTP/1.1\r\n\r\n", 400, "path"},
        {"GET /%00 HTTP/1.1\r\n\r\n", 400, "path"},
        {"GET  / HTTP/1.1\r\n\r\n", 400, "request line"},
        {"G(T / HTTP/1.1\r\n\r\n", 400, "method"},
        {"GET / HTTP/1.1 extra\r\n\r\n", 400, "request line"},
        {"GET / HTTX/1.1\r\n\r\n", 400, "version"},
        {"\r\n\r\n\r\n\r\n\r\n\r\n", 400, "request line"},
    };
    for (const auto& k : cases) {
        SCOPED_TRACE(k.request);
        RequestReader r(limits, 100);
        feed_all(r, k.request);
        expect_refused(r, k.status);
        EXPECT_EQ(r.error_field(), k.field) << r.error_reason();
    }
}

}  // namespace
}  // namespace granary::server::http
