#pragma once
// A configuration section's keys in one table: each entry is a key's name, the struct field it
// fills and the range it accepts. The default is the field's value in a default-constructed
// struct, written once, where the struct is declared: reading a section starts from that struct
// and an absent key leaves its field alone. The same table lists the section's keys and
// defaults (key_defaults), which a test compares with docs/config.md and
// systemd/cavemapd.sample.json (docs/config.md, "How the keys are checked").
//
//   const ConfigKeys<ApiConfig>& api_keys() {
//     static const ConfigKeys<ApiConfig> keys = {
//         key("bind", &ApiConfig::bind),
//         key("port", &ApiConfig::port, 0, 65535),
//         key("max_queue_mb", &ApiConfig::max_queue_bytes, 1, 1024, kMiB),  // file: MiB
//     };
//     return keys;
//   }
//   ApiConfig a;  read_keys(node, api_keys(), a);  // then the checks that tie keys together
//
// Errors are ConfigNode's, naming the key path. A key whose reading is not a field's (a choice
// of two spellings, a list, a check that needs another key) is a custom() entry: its own read
// and its own default's JSON, still one entry of the table.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::protocol {

template <class S>
struct ConfigKey {
  std::string_view name;
  // Reads the key into the struct when present; an absent key leaves the field as it is.
  std::function<void(ConfigNode&, S&)> read;
  // The field as the file writes it; empty for a key with no default (absent means unset).
  std::function<nlohmann::json(const S&)> value;
  // docs/config.md's text for a default that is not one value ("the driver's default").
  std::string_view described;

  // The same entry with docs/config.md's text for its default.
  [[nodiscard]] ConfigKey described_as(std::string_view text) && {
    described = text;
    return std::move(*this);
  }
};

template <class S>
using ConfigKeys = std::vector<ConfigKey<S>>;

// One key as documented: its full path ("api.http.port"), its default as the file writes it
// (none: the key is absent unless given) and docs/config.md's text when that is not a value.
struct KeyDefault {
  std::string path;
  std::optional<nlohmann::json> value;
  std::string described;
};
using KeyDefaults = std::vector<KeyDefault>;

inline constexpr std::int64_t kMiB = std::int64_t{1} << 20;

namespace config_keys_detail {

template <class T>
struct is_duration : std::false_type {};
template <class R, class P>
struct is_duration<std::chrono::duration<R, P>> : std::true_type {};

}  // namespace config_keys_detail

// bool, std::string, std::filesystem::path: any value of the type.
template <class S, class T>
ConfigKey<S> key(std::string_view name, T S::*field) {
  ConfigKey<S> k{name, {}, {}, {}};
  if constexpr (std::is_same_v<T, bool>) {
    k.read = [name, field](ConfigNode& n, S& s) { s.*field = n.get_bool(name, s.*field); };
    k.value = [field](const S& s) { return nlohmann::json(s.*field); };
  } else if constexpr (std::is_same_v<T, std::string>) {
    k.read = [name, field](ConfigNode& n, S& s) { s.*field = n.get_string(name, s.*field); };
    k.value = [field](const S& s) { return nlohmann::json(s.*field); };
  } else {
    static_assert(std::is_same_v<T, std::filesystem::path>, "key(name, field): bool or string");
    k.read = [name, field](ConfigNode& n, S& s) {
      s.*field = n.get_string(name, (s.*field).string());
    };
    k.value = [field](const S& s) { return nlohmann::json((s.*field).string()); };
  }
  return k;
}

// An enum, by the names in its table (in the table's order in "is not one of" messages).
template <class S, class E, std::size_t N>
ConfigKey<S> key(std::string_view name, E S::*field, const EnumNames<E, N>& names) {
  ConfigKey<S> k{name, {}, {}, {}};
  k.read = [name, field, &names](ConfigNode& n, S& s) {
    s.*field = n.get_enum(name, s.*field, names);
  };
  k.value = [field, &names](const S& s) { return nlohmann::json(names.name(s.*field)); };
  return k;
}

// A number within min..max as the file writes it: an integer for integral fields and
// durations (in the duration's own unit), a number for floating-point fields, a number or null
// for std::optional<double>. The field holds the file's value times `scale` (kMiB: the file
// says MiB, the field holds bytes; 1000.0: kHz in the file, Hz in the field).
template <class S, class T, class Bound, class Scale = int>
ConfigKey<S> key(std::string_view name, T S::*field, Bound min, Bound max, Scale scale = 1) {
  ConfigKey<S> k{name, {}, {}, {}};
  if constexpr (std::is_same_v<T, std::optional<double>>) {
    k.read = [name, field, min, max](ConfigNode& n, S& s) {
      if (n.has(name)) {
        s.*field = n.get_optional_double(name, static_cast<double>(min), static_cast<double>(max));
      }
    };
    k.value = [field](const S& s) {
      return s.*field ? nlohmann::json(*(s.*field)) : nlohmann::json(nullptr);
    };
  } else if constexpr (std::is_floating_point_v<T>) {
    const double f = static_cast<double>(scale);
    k.read = [name, field, min, max, f](ConfigNode& n, S& s) {
      s.*field = static_cast<T>(n.get_double(name, static_cast<double>(s.*field) / f,
                                             static_cast<double>(min), static_cast<double>(max)) *
                                f);
    };
    k.value = [field, f](const S& s) { return nlohmann::json(static_cast<double>(s.*field) / f); };
  } else if constexpr (config_keys_detail::is_duration<T>::value) {
    const auto f = static_cast<std::int64_t>(scale);
    k.read = [name, field, min, max, f](ConfigNode& n, S& s) {
      s.*field = T(n.get_int(name, static_cast<std::int64_t>((s.*field).count()) / f,
                             static_cast<std::int64_t>(min), static_cast<std::int64_t>(max)) *
                   f);
    };
    k.value = [field, f](const S& s) {
      return nlohmann::json(static_cast<std::int64_t>((s.*field).count()) / f);
    };
  } else {
    static_assert(std::is_integral_v<T> && !std::is_same_v<T, bool>, "key: a number");
    const auto f = static_cast<std::int64_t>(scale);
    k.read = [name, field, min, max, f](ConfigNode& n, S& s) {
      s.*field =
          static_cast<T>(n.get_int(name, static_cast<std::int64_t>(s.*field) / f,
                                   static_cast<std::int64_t>(min), static_cast<std::int64_t>(max)) *
                         f);
    };
    k.value = [field, f](const S& s) {
      return nlohmann::json(static_cast<std::int64_t>(s.*field) / f);
    };
  }
  return k;
}

// A key read its own way; `value` gives its default's JSON from the struct (empty: none).
template <class S>
ConfigKey<S> custom(std::string_view name, std::function<void(ConfigNode&, S&)> read,
                    std::function<nlohmann::json(const S&)> value) {
  return ConfigKey<S>{name, std::move(read), std::move(value), {}};
}

// A table of a member struct's keys as keys of the outer struct (the same JSON object).
template <class S, class Inner>
ConfigKeys<S> within(Inner S::*member, const ConfigKeys<Inner>& keys) {
  ConfigKeys<S> out;
  for (const ConfigKey<Inner>& k : keys) {
    ConfigKey<S> o{k.name, {}, {}, k.described};
    o.read = [member, read = k.read](ConfigNode& n, S& s) { read(n, s.*member); };
    if (k.value) o.value = [member, value = k.value](const S& s) { return value(s.*member); };
    out.push_back(std::move(o));
  }
  return out;
}

template <class S>
ConfigKeys<S> joined(std::initializer_list<ConfigKeys<S>> tables) {
  ConfigKeys<S> out;
  for (const ConfigKeys<S>& t : tables) out.insert(out.end(), t.begin(), t.end());
  return out;
}

// Reads every key of the table, in order, into `s`.
template <class S>
void read_keys(ConfigNode& node, const ConfigKeys<S>& keys, S& s) {
  for (const ConfigKey<S>& k : keys) k.read(node, s);
}

// Appends the table's keys with their values in `s` (the defaults, for a default-constructed
// struct), each path `prefix` + name.
template <class S>
void add_defaults(KeyDefaults& out, std::string_view prefix, const ConfigKeys<S>& keys,
                  const S& s = S{}) {
  for (const ConfigKey<S>& k : keys) {
    KeyDefault d{std::string(prefix) + std::string(k.name), std::nullopt, std::string(k.described)};
    if (k.value) d.value = k.value(s);
    out.push_back(std::move(d));
  }
}

// Appends `section`'s entries under `prefix` ("pose." + "boat.gps_sigma_m").
inline void add_defaults(KeyDefaults& out, std::string_view prefix, const KeyDefaults& section) {
  for (const KeyDefault& d : section) {
    out.push_back({std::string(prefix) + d.path, d.value, d.described});
  }
}

}  // namespace cavemap::protocol
