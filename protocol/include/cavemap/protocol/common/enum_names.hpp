#pragma once
// An enum's names in one table, read both ways: the name a value is written as (JSON, STATUS,
// logs) and the value a name in a configuration or a request stands for. One table an enum, next
// to the enum, so the spelling exists once and a new value cannot be written but not parsed.

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

namespace cavemap {

template <class E>
struct EnumName {
  E value;
  std::string_view name;
};

template <class E, std::size_t N>
struct EnumNames {
  std::array<EnumName<E>, N> entries;

  // The value's name; "?" for a value the table lacks (a bug: each table's test lists them all).
  [[nodiscard]] constexpr std::string_view name(E value) const {
    for (const EnumName<E>& e : entries) {
      if (e.value == value) return e.name;
    }
    return "?";
  }
  // The value a name stands for, or nothing for a name the table lacks.
  [[nodiscard]] constexpr std::optional<E> value(std::string_view name) const {
    for (const EnumName<E>& e : entries) {
      if (e.name == name) return e.value;
    }
    return std::nullopt;
  }
  // Whether the table names each of the values 0 .. count-1 exactly once. For an enum that ends
  // in count_, `static_assert(names.names_each_value_once(count))` refuses a value added without
  // a name, as -Wswitch does for a switch.
  [[nodiscard]] constexpr bool names_each_value_once(std::size_t count) const {
    if (N != count) return false;
    for (std::size_t v = 0; v < count; ++v) {
      std::size_t seen = 0;
      for (const EnumName<E>& e : entries) seen += static_cast<std::size_t>(e.value) == v ? 1 : 0;
      if (seen != 1) return false;
    }
    return true;
  }
  // Every name, in the table's order (for "one of ..." messages and choices).
  [[nodiscard]] constexpr std::array<std::string_view, N> names() const {
    std::array<std::string_view, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = entries[i].name;
    return out;
  }
};

}  // namespace cavemap
