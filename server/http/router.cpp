#include "http/router.hpp"

namespace granary::server::http {

Router& Router::Get(const std::string& pattern, Handler handler) {
    get_routes_.push_back({std::regex(pattern), std::move(handler)});
    return *this;
}
Router& Router::Post(const std::string& pattern, Handler handler) {
    post_routes_.push_back({std::regex(pattern), std::move(handler)});
    return *this;
}
Router& Router::set_pre_routing_handler(HandlerWithResponse handler) {
    pre_routing_ = std::move(handler);
    return *this;
}
Router& Router::set_error_handler(HandlerWithResponse handler) {
    error_ = std::move(handler);
    return *this;
}
Router& Router::set_exception_handler(ExceptionHandler handler) {
    exception_ = std::move(handler);
    return *this;
}
Router& Router::set_refusal_handler(RefusalHandler handler) {
    refusal_ = std::move(handler);
    return *this;
}
Router& Router::set_admission_handler(HandlerWithResponse handler) {
    admission_ = std::move(handler);
    return *this;
}
Router& Router::set_payload_max_length(std::size_t bytes) {
    payload_max_length_ = bytes;
    return *this;
}

const std::vector<Router::Route>* Router::routes_for(const std::string& method) const {
    if (method == "GET" || method == "HEAD") return &get_routes_;
    if (method == "POST") return &post_routes_;
    return nullptr;
}

void Router::finish(const httplib::Request& req, httplib::Response& res) const {
    if (res.status == -1) res.status = 200;
    if (res.status >= 400 && error_) error_(req, res);
}

void Router::handle(httplib::Request& req, httplib::Response& res) const {
    try {
        if (pre_routing_ && pre_routing_(req, res) == HandlerResponse::Handled) return finish(req, res);
        if (const auto* routes = routes_for(req.method)) {
            for (const auto& route : *routes) {
                if (std::regex_match(req.path, req.matches, route.pattern)) {
                    route.handler(req, res);
                    return finish(req, res);
                }
            }
        }
        // The path exists for another method: 405 with the methods it has.
        std::string allow;
        std::smatch unused;
        auto has = [&](const std::vector<Route>& routes) {
            for (const auto& r : routes)
                if (std::regex_match(req.path, unused, r.pattern)) return true;
            return false;
        };
        if (has(get_routes_)) allow += "GET, HEAD";
        if (has(post_routes_)) allow += allow.empty() ? "POST" : ", POST";
        res.status = allow.empty() ? 404 : 405;
        if (!allow.empty()) {
            res.set_header("Allow", allow);
            res.reason = req.method + " " + req.path + " is not served; it has " + allow;
        }
    } catch (...) {
        res = httplib::Response();
        res.status = 500;
        if (exception_) exception_(req, res, std::current_exception());
    }
    finish(req, res);
}

std::optional<httplib::Response> Router::admit(const httplib::Request& req) const {
    if (!admission_) return std::nullopt;
    httplib::Response res;
    try {
        try {
            if (admission_(req, res) == HandlerResponse::Unhandled) return std::nullopt;
        } catch (...) {
            res = httplib::Response();
            res.status = 500;
            if (exception_) exception_(req, res, std::current_exception());
        }
        finish(req, res);
    } catch (...) {   // the error handlers themselves failed: a bare 500, on the loop thread too
        res = httplib::Response();
        res.status = 500;
    }
    return res;
}

httplib::Response Router::refusal(const httplib::Request& req, int status, const std::string& field,
                                  const std::string& reason) const {
    httplib::Response res;
    res.status = status;
    if (refusal_) {
        refusal_(req, res, field, reason);
    } else {
        res.reason = reason;
        if (error_) error_(req, res);
    }
    return res;
}

}  // namespace granary::server::http
