#pragma once
// Strict, typed reading of JSON configuration with key paths in every error.
//
// Each read marks its key as used; finish() rejects keys nobody read, so a typo in the config
// file stops start-up instead of silently falling back to a default. Errors are thrown as
// ConfigError while a config is being read and turned into values at the boundary
// (parse functions return tl::expected).

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::protocol {

class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& message) : std::runtime_error(message) {}
};

class ConfigNode {
 public:
  // `value` must outlive the node. `path` is this node's key path ("" for the root).
  ConfigNode(const nlohmann::json& value, std::string path);
  ~ConfigNode();
  ConfigNode(const ConfigNode&) = delete;
  ConfigNode& operator=(const ConfigNode&) = delete;
  ConfigNode(ConfigNode&&) noexcept;
  ConfigNode& operator=(ConfigNode&&) = delete;

  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] std::string key_path(std::string_view key) const;
  [[nodiscard]] bool has(std::string_view key) const;

  // Typed reads: a missing key gives the fallback; a present key of the wrong type or out of
  // range throws ConfigError naming the key path.
  bool get_bool(std::string_view key, bool fallback);
  std::int64_t get_int(std::string_view key, std::int64_t fallback, std::int64_t min,
                       std::int64_t max);
  double get_double(std::string_view key, double fallback, double min, double max);
  std::string get_string(std::string_view key, std::string fallback);
  std::string get_choice(std::string_view key, std::string fallback,
                         std::initializer_list<std::string_view> choices);
  std::string get_choice(std::string_view key, std::string fallback,
                         std::span<const std::string_view> choices);
  // A name from the enum's table (enum_names.hpp), as its value; the fallback's name by default.
  template <class E, std::size_t N>
  E get_enum(std::string_view key, E fallback, const EnumNames<E, N>& names) {
    const auto choices = names.names();
    const std::string s = get_choice(key, std::string(names.name(fallback)), choices);
    return names.value(s).value_or(fallback);
  }
  std::optional<double> get_optional_double(std::string_view key, double min, double max);

  // A sub-object; a missing key gives an empty object (all defaults).
  ConfigNode child(std::string_view key);
  // The raw value (marks the key used); nullptr when absent.
  const nlohmann::json* raw(std::string_view key);
  // Keys of this object, in order (for maps keyed by name, e.g. "devices").
  [[nodiscard]] std::set<std::string> keys() const;

  [[noreturn]] void fail(std::string_view key, const std::string& what) const;
  // Throws if a key was present that no read consumed.
  void finish() const;

 private:
  const nlohmann::json* value_;
  std::string path_;
  std::set<std::string, std::less<>> used_;
};

}  // namespace cavemap::protocol
