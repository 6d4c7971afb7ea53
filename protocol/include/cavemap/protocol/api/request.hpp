#pragma once
// Parsing one API request line (docs/api.md): pure, so it can be fuzzed and tested without a
// socket. The server dispatches on `cmd`; every failure is a message for an ERROR reply.

#include <cstddef>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>
#include <tl/expected.hpp>

namespace cavemap::protocol::api {

struct Request {
  std::string cmd;
  nlohmann::json body;  // the whole request object (arguments beside "cmd")
};

// `token`: when non-empty, the request must carry it as "token" (compared in constant time).
[[nodiscard]] tl::expected<Request, std::string> parse_request(std::string_view line,
                                                               std::string_view token);

// Typed argument access for command handlers; failures are ERROR messages naming the argument.
[[nodiscard]] tl::expected<double, std::string> number_arg(const nlohmann::json& body,
                                                           std::string_view name, double fallback,
                                                           double min, double max);
[[nodiscard]] tl::expected<bool, std::string> bool_arg(const nlohmann::json& body,
                                                       std::string_view name, bool fallback);
[[nodiscard]] tl::expected<std::string, std::string> string_arg(const nlohmann::json& body,
                                                                std::string_view name,
                                                                std::string fallback);

}  // namespace cavemap::protocol::api
