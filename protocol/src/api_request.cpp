#include "cavemap/protocol/api/request.hpp"

#include <cmath>

#include <fmt/format.h>

namespace cavemap::protocol::api {
namespace {

// Compares without an early exit, so a token cannot be found one byte at a time by timing.
bool constant_time_equal(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff = static_cast<unsigned char>(
        diff | (static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i])));
  }
  return diff == 0;
}

}  // namespace

tl::expected<Request, std::string> parse_request(std::string_view line, std::string_view token) {
  nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return tl::unexpected(std::string("request is not valid JSON"));
  if (!j.is_object()) return tl::unexpected(std::string("request must be a JSON object"));
  if (!token.empty()) {
    const auto t = j.find("token");
    if (t == j.end() || !t->is_string() ||
        !constant_time_equal(t->get_ref<const std::string&>(), token)) {
      return tl::unexpected(std::string("a valid \"token\" is required"));
    }
  }
  const auto cmd = j.find("cmd");
  if (cmd == j.end() || !cmd->is_string()) {
    return tl::unexpected(std::string("request has no \"cmd\" string"));
  }
  Request r;
  r.cmd = cmd->get<std::string>();
  r.body = std::move(j);
  return r;
}

tl::expected<double, std::string> number_arg(const nlohmann::json& body, std::string_view name,
                                             double fallback, double min, double max) {
  const auto it = body.find(name);
  if (it == body.end()) return fallback;
  if (!it->is_number()) return tl::unexpected(fmt::format("\"{}\" must be a number", name));
  const double v = it->get<double>();
  if (!std::isfinite(v) || v < min || v > max) {
    return tl::unexpected(fmt::format("\"{}\": {} is out of range ({}..{})", name, v, min, max));
  }
  return v;
}

tl::expected<bool, std::string> bool_arg(const nlohmann::json& body, std::string_view name,
                                         bool fallback) {
  const auto it = body.find(name);
  if (it == body.end()) return fallback;
  if (!it->is_boolean()) return tl::unexpected(fmt::format("\"{}\" must be true or false", name));
  return it->get<bool>();
}

tl::expected<std::string, std::string> string_arg(const nlohmann::json& body, std::string_view name,
                                                  std::string fallback) {
  const auto it = body.find(name);
  if (it == body.end()) return fallback;
  if (!it->is_string()) return tl::unexpected(fmt::format("\"{}\" must be a string", name));
  return it->get<std::string>();
}

}  // namespace cavemap::protocol::api
