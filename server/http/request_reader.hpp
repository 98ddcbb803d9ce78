#pragma once
// One HTTP/1.1 request read incrementally from whatever bytes have arrived: the request line,
// the header fields, then a Content-Length or chunked body. Each limit is checked as the bytes
// come in, so a request over a limit fails at that point and the rest of it is never stored.
#include <cstddef>
#include <string>

#include <httplib.h>

#include "http/limits.hpp"

namespace granary::server::http {

class RequestReader {
public:
    enum class State { head, body, complete, failed };

    RequestReader(const Limits& limits, std::size_t max_body_bytes);

    // Reads from data until the request is complete or has failed; returns the bytes used
    // (the rest belongs to the next request on the connection).
    std::size_t feed(const char* data, std::size_t size);

    State state() const { return state_; }
    bool started() const { return started_; }
    // The head is read, a body is to follow and the client waits for "100 Continue" before sending it.
    bool expects_continue() const { return expect_continue_ && state_ == State::body; }
    // Whether the client lets the connection stay open after the response (HTTP/1.1 default).
    bool keep_alive() const { return keep_alive_; }
    bool head_only() const { return request_.method == "HEAD"; }

    // Once failed: the status to answer with, and the field and reason to name.
    int error_status() const { return error_status_; }
    const std::string& error_field() const { return error_field_; }
    const std::string& error_reason() const { return error_reason_; }

    // Method, target, path, params, version and headers once the head is read; body once complete.
    httplib::Request& request() { return request_; }

private:
    enum class BodyMode { none, length, chunked };
    enum class ChunkState { size_line, data, data_end, trailer };

    std::size_t feed_head(const char* data, std::size_t size);
    std::size_t feed_length_body(const char* data, std::size_t size);
    std::size_t feed_chunked_body(const char* data, std::size_t size);
    void head_line(std::string line);
    void request_line(const std::string& line);
    void header_line(const std::string& line);
    void end_of_head();
    void chunk_size_line(const std::string& line);
    void fail(int status, std::string field, std::string reason);

    const Limits& limits_;
    std::size_t max_body_bytes_;
    State state_ = State::head;
    bool started_ = false;
    bool have_request_line_ = false;
    bool expect_continue_ = false;
    bool keep_alive_ = true;
    std::string line_;                 // the line being read (head, chunk size, trailer)
    std::size_t head_bytes_ = 0;       // header section bytes so far (trailers count too)
    std::size_t header_count_ = 0;
    BodyMode body_mode_ = BodyMode::none;
    std::size_t body_remaining_ = 0;   // Content-Length bytes still to come, or of the current chunk
    ChunkState chunk_state_ = ChunkState::size_line;
    httplib::Request request_;
    int error_status_ = 0;
    std::string error_field_, error_reason_;
};

}  // namespace granary::server::http
