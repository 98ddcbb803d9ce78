#include "http/request_reader.hpp"

#include <algorithm>
#include <cstring>

#include "http/percent_encoding.hpp"

namespace granary::server::http {

namespace {

constexpr std::size_t kMaxChunkSizeLine = 1024;   // hex size and extensions; nobody sends more
constexpr int kMaxLeadingEmptyLines = 4;          // RFC 9112 2.2: ignore a CRLF or so before the request line

bool is_tchar(char c) {
    if (std::isalnum(static_cast<unsigned char>(c))) return true;
    return std::strchr("!#$%&'*+-.^_`|~", c) != nullptr && c != '\0';
}

bool is_token(const std::string& s) { return !s.empty() && std::all_of(s.begin(), s.end(), is_tchar); }

std::string lower(std::string s) {
    for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

std::string trim(const std::string& s) {
    auto b = s.find_first_not_of(" \t");
    if (b == std::string::npos) return "";
    auto e = s.find_last_not_of(" \t");
    return s.substr(b, e - b + 1);
}

// Comma-separated list elements (RFC 9110 5.6.1), trimmed, empty ones dropped.
std::vector<std::string> list_elements(const std::string& value) {
    std::vector<std::string> out;
    std::size_t start = 0;
    while (start <= value.size()) {
        auto comma = value.find(',', start);
        std::string item = trim(value.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
        if (!item.empty()) out.push_back(item);
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return out;
}

enum class LineRead { more, line, too_long };

// Appends data up to and including the next '\n' to line; too_long once line would pass max_bytes.
LineRead read_line(const char* data, std::size_t size, std::size_t& used, std::size_t max_bytes, std::string& line) {
    const char* start = data + used;
    const void* nl = std::memchr(start, '\n', size - used);
    std::size_t take = nl ? static_cast<const char*>(nl) - start + 1 : size - used;
    if (line.size() + take > max_bytes) {
        used += std::min(take, max_bytes - std::min(max_bytes, line.size()));
        return LineRead::too_long;
    }
    line.append(start, take);
    used += take;
    return nl ? LineRead::line : LineRead::more;
}

// A complete line without its line ending (CRLF, or a bare LF as RFC 9112 2.2 allows);
// false when a CR appears anywhere else.
bool strip_line_end(std::string& line) {
    if (!line.empty() && line.back() == '\n') line.pop_back();
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line.find('\r') == std::string::npos;
}

}  // namespace

RequestReader::RequestReader(const Limits& limits, std::size_t max_body_bytes)
    : limits_(limits), max_body_bytes_(max_body_bytes) {}

void RequestReader::fail(int status, std::string field, std::string reason) {
    state_ = State::failed;
    error_status_ = status;
    error_field_ = std::move(field);
    error_reason_ = std::move(reason);
    line_.clear();
    line_.shrink_to_fit();
    request_.body.clear();
    request_.body.shrink_to_fit();
}

std::size_t RequestReader::feed(const char* data, std::size_t size) {
    if (size > 0) started_ = true;
    std::size_t used = 0;
    while (used < size && (state_ == State::head || state_ == State::body)) {
        if (state_ == State::head)
            used += feed_head(data + used, size - used);
        else if (body_mode_ == BodyMode::length)
            used += feed_length_body(data + used, size - used);
        else
            used += feed_chunked_body(data + used, size - used);
    }
    return used;
}

std::size_t RequestReader::feed_head(const char* data, std::size_t size) {
    std::size_t used = 0;
    while (used < size && state_ == State::head) {
        // The request line has a limit of its own; header fields share the header section's.
        std::size_t max_line = have_request_line_ ? limits_.max_header_bytes - std::min(head_bytes_, limits_.max_header_bytes)
                                                  : limits_.max_request_line_bytes + 2;
        switch (read_line(data, size, used, max_line, line_)) {
            case LineRead::more: return used;
            case LineRead::too_long:
                if (have_request_line_)
                    fail(431, "headers",
                         "the header section is larger than " + std::to_string(limits_.max_header_bytes) + " bytes");
                else
                    fail(414, "request line",
                         "the request line is longer than " + std::to_string(limits_.max_request_line_bytes) + " bytes");
                return used;
            case LineRead::line: {
                if (have_request_line_) head_bytes_ += line_.size();
                std::string line = std::move(line_);
                line_.clear();
                head_line(std::move(line));
                break;
            }
        }
    }
    return used;
}

void RequestReader::head_line(std::string line) {
    if (!strip_line_end(line)) return fail(400, have_request_line_ ? "headers" : "request line", "a bare CR in a line");
    if (!have_request_line_) {
        if (line.empty()) {
            if (++header_count_ > kMaxLeadingEmptyLines) fail(400, "request line", "empty lines instead of a request");
            return;
        }
        header_count_ = 0;
        return request_line(line);
    }
    if (line.empty()) return end_of_head();
    if (line[0] == ' ' || line[0] == '\t') return fail(400, "headers", "obsolete line folding is not accepted");
    header_line(line);
}

void RequestReader::request_line(const std::string& line) {
    have_request_line_ = true;
    auto sp1 = line.find(' ');
    auto sp2 = sp1 == std::string::npos ? sp1 : line.find(' ', sp1 + 1);
    if (sp2 == std::string::npos || line.find(' ', sp2 + 1) != std::string::npos)
        return fail(400, "request line", "must be 'METHOD /target HTTP/1.1'");
    std::string method = line.substr(0, sp1);
    std::string target = line.substr(sp1 + 1, sp2 - sp1 - 1);
    std::string version = line.substr(sp2 + 1);
    if (!is_token(method)) return fail(400, "method", "not a method name");
    if (target.empty() || target[0] != '/') return fail(400, "target", "must be a path starting with '/'");
    for (unsigned char c : target)
        if (c <= 0x20 || c >= 0x7f) return fail(400, "target", "contains a control, space or non-ASCII byte");
    if (version.size() != 8 || version.compare(0, 5, "HTTP/") != 0 || !std::isdigit(static_cast<unsigned char>(version[5])) ||
        version[6] != '.' || !std::isdigit(static_cast<unsigned char>(version[7])))
        return fail(400, "version", "not an HTTP version");
    if (version != "HTTP/1.1" && version != "HTTP/1.0") return fail(505, "version", version + " is not supported");
    auto path = percent_decode(std::string_view(target).substr(0, target.find('?')), false);
    if (!path) return fail(400, "path", "malformed percent-encoding");
    if (path->find('\0') != std::string::npos) return fail(400, "path", "contains a NUL byte");
    request_.method = std::move(method);
    request_.version = std::move(version);
    request_.path = std::move(*path);
    request_.params = query_params(target);
    request_.target = std::move(target);
    keep_alive_ = request_.version == "HTTP/1.1";
}

void RequestReader::header_line(const std::string& line) {
    if (++header_count_ > limits_.max_header_count)
        return fail(431, "headers", "more than " + std::to_string(limits_.max_header_count) + " header fields");
    auto colon = line.find(':');
    if (colon == std::string::npos) return fail(400, "headers", "a header line without ':'");
    std::string name = line.substr(0, colon);
    if (!is_token(name)) return fail(400, "headers", name.substr(0, 64).insert(0, 1, '\'') + "' is not a header name");
    std::string value = trim(line.substr(colon + 1));
    for (unsigned char c : value)
        if ((c < 0x20 && c != '\t') || c == 0x7f) return fail(400, name, "contains a control character");
    request_.headers.emplace(std::move(name), std::move(value));
}

void RequestReader::end_of_head() {
    const auto& headers = request_.headers;
    auto joined = [&](const std::string& key) {
        std::string all;
        auto [b, e] = headers.equal_range(key);
        for (auto it = b; it != e; ++it) all += (all.empty() ? "" : ",") + it->second;
        return all;
    };
    for (const auto& token : list_elements(lower(joined("Connection")))) {
        if (token == "close") keep_alive_ = false;
        if (token == "keep-alive" && request_.version == "HTTP/1.0") keep_alive_ = true;
    }
    const bool has_length = headers.count("Content-Length") > 0;
    if (headers.count("Transfer-Encoding")) {
        // Both framings at once is how requests are smuggled past proxies: refuse it.
        if (has_length) return fail(400, "Transfer-Encoding", "given together with Content-Length");
        if (request_.version == "HTTP/1.0") return fail(400, "Transfer-Encoding", "not defined in HTTP/1.0");
        auto codings = list_elements(lower(joined("Transfer-Encoding")));
        if (codings.size() != 1 || codings[0] != "chunked")
            return fail(501, "Transfer-Encoding", "only 'chunked' is supported");
        body_mode_ = BodyMode::chunked;
        chunk_state_ = ChunkState::size_line;
    } else if (has_length) {
        std::string first;
        for (const auto& item : list_elements(joined("Content-Length"))) {
            if (item.size() > 18 || !std::all_of(item.begin(), item.end(), [](char c) { return c >= '0' && c <= '9'; }))
                return fail(400, "Content-Length", "must be a decimal byte count");
            if (!first.empty() && item != first) return fail(400, "Content-Length", "given twice with different values");
            first = item;
        }
        if (first.empty()) return fail(400, "Content-Length", "must be a decimal byte count");
        std::size_t length = std::stoull(first);
        if (length > max_body_bytes_)
            return fail(413, "body",
                        "request body is larger than " + std::to_string(max_body_bytes_) + " bytes (Content-Length " +
                            first + ")");
        body_mode_ = length > 0 ? BodyMode::length : BodyMode::none;
        body_remaining_ = length;
        // Grow with the bytes that arrive, not with what the client announces.
        request_.body.reserve(std::min<std::size_t>(length, 1 << 20));
    }
    if (headers.count("Expect")) {
        if (lower(joined("Expect")) != "100-continue") return fail(417, "Expect", "only '100-continue' is supported");
        expect_continue_ = body_mode_ != BodyMode::none;
    }
    state_ = body_mode_ == BodyMode::none ? State::complete : State::body;
}

std::size_t RequestReader::feed_length_body(const char* data, std::size_t size) {
    std::size_t take = std::min(size, body_remaining_);
    request_.body.append(data, take);
    body_remaining_ -= take;
    if (body_remaining_ == 0) state_ = State::complete;
    return take;
}

void RequestReader::chunk_size_line(const std::string& line) {
    std::string size_text = trim(line.substr(0, line.find(';')));
    if (size_text.empty() || size_text.size() > 16 || !std::all_of(size_text.begin(), size_text.end(), [](char c) {
            return std::isxdigit(static_cast<unsigned char>(c));
        }))
        return fail(400, "body", "malformed chunk size '" + size_text.substr(0, 20) + "'");
    std::size_t chunk = std::stoull(size_text, nullptr, 16);
    if (chunk > max_body_bytes_ - request_.body.size())
        return fail(413, "body", "request body is larger than " + std::to_string(max_body_bytes_) + " bytes");
    if (chunk == 0) {
        chunk_state_ = ChunkState::trailer;
        header_count_ = 0;
        head_bytes_ = 0;
    } else {
        chunk_state_ = ChunkState::data;
        body_remaining_ = chunk;
    }
}

std::size_t RequestReader::feed_chunked_body(const char* data, std::size_t size) {
    std::size_t used = 0;
    while (used < size && state_ == State::body) {
        if (chunk_state_ == ChunkState::data) {
            std::size_t take = std::min(size - used, body_remaining_);
            request_.body.append(data + used, take);
            used += take;
            body_remaining_ -= take;
            if (body_remaining_ == 0) chunk_state_ = ChunkState::data_end;
            continue;
        }
        std::size_t max_line = chunk_state_ == ChunkState::size_line ? kMaxChunkSizeLine
                               : chunk_state_ == ChunkState::data_end
                                   ? 2
                                   : limits_.max_header_bytes - std::min(head_bytes_, limits_.max_header_bytes);
        LineRead got = read_line(data, size, used, max_line, line_);
        if (got == LineRead::more) break;
        if (got == LineRead::too_long) {
            if (chunk_state_ == ChunkState::trailer)
                fail(431, "headers", "the trailer section is larger than " + std::to_string(limits_.max_header_bytes) + " bytes");
            else
                fail(400, "body", chunk_state_ == ChunkState::size_line ? "chunk size line too long"
                                                                         : "chunk data not followed by CRLF");
            break;
        }
        std::string line = std::move(line_);
        line_.clear();
        if (chunk_state_ == ChunkState::trailer) head_bytes_ += line.size();
        if (!strip_line_end(line)) {
            fail(400, "body", "a bare CR in the chunked framing");
            break;
        }
        switch (chunk_state_) {
            case ChunkState::size_line: chunk_size_line(line); break;
            case ChunkState::data_end:
                if (!line.empty()) fail(400, "body", "chunk data not followed by CRLF");
                else chunk_state_ = ChunkState::size_line;
                break;
            case ChunkState::trailer:
                // Trailer fields are read (within the header limits) and dropped: no route uses them.
                if (line.empty()) state_ = State::complete;
                else if (++header_count_ > limits_.max_header_count) fail(431, "headers", "too many trailer fields");
                break;
            case ChunkState::data: break;
        }
    }
    return used;
}

}  // namespace granary::server::http
