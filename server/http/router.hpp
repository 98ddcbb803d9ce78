#pragma once
// Routes by method and regex over the decoded path, as httplib::Server routes them: the
// first pattern that matches the whole path wins and fills Request::matches. A pre-routing
// handler may answer first (auth); every answer with a status >= 400 passes the error handler.
// An admission handler decides from a complete request, before it takes a handler thread,
// whether it may have one at all (auth again): the connection layer asks it on its loop thread.
#include <cstddef>
#include <exception>
#include <functional>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include <httplib.h>

namespace granary::server::http {

class Router {
public:
    enum class HandlerResponse { Handled, Unhandled };
    using Handler = std::function<void(const httplib::Request&, httplib::Response&)>;
    using HandlerWithResponse = std::function<HandlerResponse(const httplib::Request&, httplib::Response&)>;
    using ExceptionHandler = std::function<void(const httplib::Request&, httplib::Response&, std::exception_ptr)>;
    // Writes the body of a refusal: res.status is set; field and reason say what and why.
    using RefusalHandler = std::function<void(const httplib::Request&, httplib::Response&, const std::string& field,
                                              const std::string& reason)>;

    Router& Get(const std::string& pattern, Handler handler);    // HEAD is served by the same routes
    Router& Post(const std::string& pattern, Handler handler);
    Router& set_pre_routing_handler(HandlerWithResponse handler);
    Router& set_error_handler(HandlerWithResponse handler);
    Router& set_exception_handler(ExceptionHandler handler);
    Router& set_refusal_handler(RefusalHandler handler);
    // Handled: the request is refused with res, which it has filled. It runs on the connection
    // layer's only loop thread, so it must be cheap and never block (no database, no I/O).
    Router& set_admission_handler(HandlerWithResponse handler);
    Router& set_payload_max_length(std::size_t bytes);
    std::size_t payload_max_length() const { return payload_max_length_; }

    // Answers a complete request.
    void handle(httplib::Request& req, httplib::Response& res) const;
    // Nullopt when the request may go on to a handler thread; else the answer that refuses it
    // (passed the error handler), never an exception.
    std::optional<httplib::Response> admit(const httplib::Request& req) const;
    // The answer to a request the connection layer refuses itself (too large, malformed, too
    // slow, too many connections); req holds what was read of it, perhaps nothing.
    httplib::Response refusal(const httplib::Request& req, int status, const std::string& field,
                              const std::string& reason) const;

private:
    struct Route {
        std::regex pattern;
        Handler handler;
    };
    const std::vector<Route>* routes_for(const std::string& method) const;
    void finish(const httplib::Request& req, httplib::Response& res) const;

    std::vector<Route> get_routes_, post_routes_;
    HandlerWithResponse pre_routing_, error_, admission_;
    ExceptionHandler exception_;
    RefusalHandler refusal_;
    std::size_t payload_max_length_ = 8 << 20;
};

}  // namespace granary::server::http
