#include "log_time.hpp"

#include <ctime>

#include <fmt/format.h>

namespace cavemap::tools {
namespace {

std::optional<double> parse_seconds(std::string_view text) {
  // [[h:]m:]s[.frac]
  double total = 0.0;
  std::size_t pos = 0;
  int fields = 0;
  while (true) {
    const std::size_t colon = text.find(':', pos);
    const std::string part(
        text.substr(pos, colon == std::string_view::npos ? text.npos : colon - pos));
    if (part.empty()) return std::nullopt;
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(part, &used);
    } catch (const std::exception&) {
      return std::nullopt;
    }
    if (used != part.size() || v < 0) return std::nullopt;
    total = total * 60.0 + v;
    if (++fields > 3) return std::nullopt;
    if (colon == std::string_view::npos) break;
    pos = colon + 1;
  }
  return total;
}

}  // namespace

std::string format_utc(std::uint64_t utc_ns) {
  const auto secs = static_cast<std::time_t>(utc_ns / 1'000'000'000ULL);
  std::tm tm{};
  ::gmtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return fmt::format("{}.{:03}Z", buf, (utc_ns / 1'000'000ULL) % 1000);
}

std::optional<std::uint64_t> parse_time_spec(std::string_view text, std::uint64_t log_start_ns) {
  if (text.size() >= 20 && text[4] == '-' && text[10] == 'T' && text.back() == 'Z') {
    std::tm tm{};
    const std::string s(text.substr(0, 19));
    const char* end = ::strptime(s.c_str(), "%Y-%m-%dT%H:%M:%S", &tm);
    if (end == nullptr || *end != '\0') return std::nullopt;
    const std::time_t t = ::timegm(&tm);
    if (t < 0) return std::nullopt;
    double frac = 0.0;
    const std::string_view rest = text.substr(19, text.size() - 20);
    if (!rest.empty()) {
      if (rest[0] != '.') return std::nullopt;
      auto f = parse_seconds("0" + std::string(rest));
      if (!f) return std::nullopt;
      frac = *f;
    }
    return static_cast<std::uint64_t>(t) * 1'000'000'000ULL +
           static_cast<std::uint64_t>(frac * 1e9);
  }
  const auto secs = parse_seconds(text);
  if (!secs) return std::nullopt;
  return log_start_ns + static_cast<std::uint64_t>(*secs * 1e9);
}

}  // namespace cavemap::tools
