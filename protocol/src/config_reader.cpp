#include "cavemap/protocol/common/config_reader.hpp"

#include <cmath>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace cavemap::protocol {
namespace {

const char* type_name(const nlohmann::json& v) {
  switch (v.type()) {
    case nlohmann::json::value_t::null:
      return "null";
    case nlohmann::json::value_t::boolean:
      return "a boolean";
    case nlohmann::json::value_t::number_integer:
    case nlohmann::json::value_t::number_unsigned:
      return "an integer";
    case nlohmann::json::value_t::number_float:
      return "a number";
    case nlohmann::json::value_t::string:
      return "a string";
    case nlohmann::json::value_t::array:
      return "an array";
    case nlohmann::json::value_t::object:
      return "an object";
    default:
      return "a value";
  }
}

const nlohmann::json& empty_object() {
  static const nlohmann::json kEmpty = nlohmann::json::object();
  return kEmpty;
}

}  // namespace

ConfigNode::ConfigNode(const nlohmann::json& value, std::string path)
    : value_(&value), path_(std::move(path)) {
  if (!value_->is_object()) {
    throw ConfigError(fmt::format("{}: expected an object, got {}",
                                  path_.empty() ? "(top level)" : path_, type_name(*value_)));
  }
}

ConfigNode::~ConfigNode() = default;
ConfigNode::ConfigNode(ConfigNode&&) noexcept = default;

std::string ConfigNode::key_path(std::string_view key) const {
  return path_.empty() ? std::string(key) : fmt::format("{}.{}", path_, key);
}

bool ConfigNode::has(std::string_view key) const {
  return value_->contains(key);
}

void ConfigNode::fail(std::string_view key, const std::string& what) const {
  throw ConfigError(fmt::format("{}: {}", key_path(key), what));
}

const nlohmann::json* ConfigNode::raw(std::string_view key) {
  auto it = value_->find(key);
  if (it == value_->end()) return nullptr;
  used_.emplace(key);
  return &*it;
}

bool ConfigNode::get_bool(std::string_view key, bool fallback) {
  const nlohmann::json* v = raw(key);
  if (v == nullptr) return fallback;
  if (!v->is_boolean()) fail(key, fmt::format("expected true or false, got {}", v->dump()));
  return v->get<bool>();
}

std::int64_t ConfigNode::get_int(std::string_view key, std::int64_t fallback, std::int64_t min,
                                 std::int64_t max) {
  const nlohmann::json* v = raw(key);
  if (v == nullptr) return fallback;
  std::int64_t n = 0;
  if (v->is_number_unsigned()) {
    const auto u = v->get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(max)) {
      fail(key, fmt::format("{} is out of range ({}..{})", u, min, max));
    }
    n = static_cast<std::int64_t>(u);
  } else if (v->is_number_integer()) {
    n = v->get<std::int64_t>();
  } else {
    fail(key, fmt::format("expected an integer, got {}", v->dump()));
  }
  if (n < min || n > max) fail(key, fmt::format("{} is out of range ({}..{})", n, min, max));
  return n;
}

double ConfigNode::get_double(std::string_view key, double fallback, double min, double max) {
  const nlohmann::json* v = raw(key);
  if (v == nullptr) return fallback;
  if (!v->is_number()) fail(key, fmt::format("expected a number, got {}", v->dump()));
  const double d = v->get<double>();
  if (!std::isfinite(d) || d < min || d > max) {
    fail(key, fmt::format("{} is out of range ({}..{})", d, min, max));
  }
  return d;
}

std::optional<double> ConfigNode::get_optional_double(std::string_view key, double min,
                                                      double max) {
  if (const nlohmann::json* v = raw(key); v == nullptr || v->is_null()) return std::nullopt;
  return get_double(key, 0.0, min, max);
}

std::string ConfigNode::get_string(std::string_view key, std::string fallback) {
  const nlohmann::json* v = raw(key);
  if (v == nullptr) return fallback;
  if (!v->is_string()) fail(key, fmt::format("expected a string, got {}", v->dump()));
  return v->get<std::string>();
}

std::string ConfigNode::get_choice(std::string_view key, std::string fallback,
                                   std::initializer_list<std::string_view> choices) {
  return get_choice(key, std::move(fallback),
                    std::span<const std::string_view>(choices.begin(), choices.size()));
}

std::string ConfigNode::get_choice(std::string_view key, std::string fallback,
                                   std::span<const std::string_view> choices) {
  std::string s = get_string(key, std::move(fallback));
  for (std::string_view c : choices) {
    if (c == s) return s;
  }
  fail(key, fmt::format("\"{}\" is not one of {}", s, fmt::join(choices, ", ")));
}

ConfigNode ConfigNode::child(std::string_view key) {
  const nlohmann::json* v = raw(key);
  if (v == nullptr) return ConfigNode(empty_object(), key_path(key));
  if (!v->is_object()) fail(key, fmt::format("expected an object, got {}", type_name(*v)));
  return ConfigNode(*v, key_path(key));
}

std::set<std::string> ConfigNode::keys() const {
  std::set<std::string> out;
  for (const auto& item : value_->items()) out.insert(item.key());
  return out;
}

void ConfigNode::finish() const {
  for (const auto& item : value_->items()) {
    if (!used_.contains(item.key())) fail(item.key(), "unknown key");
  }
}

}  // namespace cavemap::protocol
