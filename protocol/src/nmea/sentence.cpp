#include "cavemap/protocol/nmea/sentence.hpp"

#include <charconv>
#include <cmath>

#include <fmt/format.h>

namespace cavemap::protocol::nmea {
namespace {

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}
bool all_digits(std::string_view s) {
  for (char c : s) {
    if (!is_digit(c)) return false;
  }
  return !s.empty();
}
int two_digits(std::string_view s, std::size_t at) {
  return (s[at] - '0') * 10 + (s[at + 1] - '0');
}
bool is_upper_alnum(char c) {
  return (c >= 'A' && c <= 'Z') || is_digit(c);
}

}  // namespace

std::optional<double> parse_decimal(std::string_view text) {
  if (text.empty()) return std::nullopt;
  if (text.front() == '+') text.remove_prefix(1);
  // NMEA numbers are plain decimals: no exponents, no "inf" or "nan", no spaces.
  for (char c : text) {
    if (!is_digit(c) && c != '.' && c != '-') return std::nullopt;
  }
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v)) {
    return std::nullopt;
  }
  return v;
}

tl::expected<Sentence, DecodeError> split(Bytes frame) {
  std::string_view text = as_chars(frame);
  while (!text.empty() && (text.back() == '\r' || text.back() == '\n')) text.remove_suffix(1);
  Sentence s;
  s.text = text;
  const std::size_t star = text.rfind('*');
  if (text.empty() || (text[0] != '$' && text[0] != '!') || star == std::string_view::npos) {
    return tl::unexpected(DecodeError{"not an NMEA sentence"});
  }
  s.encapsulated = text[0] == '!';
  std::string_view rest = text.substr(1, star - 1);
  const std::size_t comma = rest.find(',');
  s.address = rest.substr(0, comma);
  if (s.address.size() < 2 || s.address.size() > 10) {
    return tl::unexpected(DecodeError{
        fmt::format("address field \"{}\" is not 2..10 characters", s.address.substr(0, 16))});
  }
  for (char c : s.address) {
    if (!is_upper_alnum(c)) {
      return tl::unexpected(DecodeError{
          fmt::format("address field \"{}\" is not upper-case letters and digits", s.address)});
    }
  }
  if (s.address[0] == 'P') {
    s.proprietary = true;
    s.type = s.address;
  } else if (s.address.size() == 5) {
    s.talker = s.address.substr(0, 2);
    s.type = s.address.substr(2);
  } else {
    // Not the talker + 3-letter form; kept whole (a few vendors, e.g. Skytraq's "STI").
    s.type = s.address;
  }
  if (comma != std::string_view::npos) {
    std::string_view f = rest.substr(comma + 1);
    while (true) {
      const std::size_t next = f.find(',');
      s.fields.push_back(f.substr(0, next));
      if (next == std::string_view::npos) break;
      f.remove_prefix(next + 1);
    }
  }
  return s;
}

void FieldReader::fail(std::size_t i, std::string_view what, std::string_view why) const {
  throw FieldError(fmt::format("{} field {} ({}): {}", s_.type, i + 1, what, why));
}

std::optional<double> FieldReader::number(std::size_t i, std::string_view what) const {
  const std::string_view f = raw(i);
  if (f.empty()) return std::nullopt;
  const auto v = parse_decimal(f);
  if (!v) fail(i, what, fmt::format("\"{}\" is not a number", f));
  return v;
}

std::optional<double> FieldReader::number(std::size_t i, std::string_view what, double min,
                                          double max) const {
  const auto v = number(i, what);
  if (v && (*v < min || *v > max)) {
    fail(i, what, fmt::format("{} is out of range ({}..{})", raw(i), min, max));
  }
  return v;
}

std::optional<int> FieldReader::integer(std::size_t i, std::string_view what, int min,
                                        int max) const {
  std::string_view f = raw(i);
  if (f.empty()) return std::nullopt;
  const std::string_view original = f;
  if (f.front() == '+') f.remove_prefix(1);
  int v = 0;
  const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
  if (ec != std::errc() || end != f.data() + f.size()) {
    fail(i, what, fmt::format("\"{}\" is not an integer", original));
  }
  if (v < min || v > max) {
    fail(i, what, fmt::format("{} is out of range ({}..{})", v, min, max));
  }
  return v;
}

std::optional<char> FieldReader::letter(std::size_t i, std::string_view what,
                                        std::string_view allowed) const {
  const std::string_view f = raw(i);
  if (f.empty()) return std::nullopt;
  if (f.size() != 1 || allowed.find(f[0]) == std::string_view::npos) {
    fail(i, what, fmt::format("\"{}\" is not one of {}", f, allowed));
  }
  return f[0];
}

std::optional<double> FieldReader::coordinate(std::size_t i, std::string_view what, int max_degrees,
                                              char positive, char negative) const {
  const std::string_view value = raw(i);
  const std::string_view hemisphere = raw(i + 1);
  if (value.empty()) return std::nullopt;  // a hemisphere letter alone still means "no data"
  const auto x = parse_decimal(value);
  if (!x || *x < 0.0) fail(i, what, fmt::format("\"{}\" is not ddmm.mmmm", value));
  // deg = floor(x / 100) + (x - 100 floor(x / 100)) / 60 (docs/protocols/nmea-kcf.md, "NMEA 0183
  // framing").
  const double degrees = std::floor(*x / 100.0);
  const double minutes = *x - 100.0 * degrees;
  if (minutes >= 60.0) fail(i, what, fmt::format("\"{}\" has 60 or more minutes", value));
  const double deg = degrees + minutes / 60.0;
  if (deg > max_degrees) {
    fail(i, what, fmt::format("\"{}\" is more than {} degrees", value, max_degrees));
  }
  if (hemisphere.size() != 1 || (hemisphere[0] != positive && hemisphere[0] != negative)) {
    fail(i + 1, "hemisphere",
         fmt::format("\"{}\" is not {} or {}", hemisphere, positive, negative));
  }
  return hemisphere[0] == negative ? -deg : deg;
}

std::optional<double> FieldReader::latitude(std::size_t i) const {
  return coordinate(i, "latitude", 90, 'N', 'S');
}
std::optional<double> FieldReader::longitude(std::size_t i) const {
  return coordinate(i, "longitude", 180, 'E', 'W');
}

std::optional<UtcTimeOfDay> FieldReader::time(std::size_t i) const {
  const std::string_view f = raw(i);
  if (f.empty()) return std::nullopt;
  const std::string_view whole = f.substr(0, f.find('.'));
  const std::string_view frac =
      whole.size() < f.size() ? f.substr(whole.size() + 1) : std::string_view{};
  if (whole.size() != 6 || !all_digits(whole) ||
      (whole.size() < f.size() && !frac.empty() && !all_digits(frac))) {
    fail(i, "UTC time", fmt::format("\"{}\" is not hhmmss.ss", f));
  }
  const int h = two_digits(whole, 0);
  const int m = two_digits(whole, 2);
  const int s = two_digits(whole, 4);
  if (h > 23 || m > 59 || s > 60) {  // 60: a leap second
    fail(i, "UTC time", fmt::format("\"{}\" is not a time of day", f));
  }
  // Milliseconds from the first three decimals; further digits are below the resolution.
  int ms = 0;
  for (std::size_t k = 0; k < 3; ++k) ms = ms * 10 + (k < frac.size() ? frac[k] - '0' : 0);
  return UtcTimeOfDay{((h * 60 + m) * 60 + s) * std::int64_t{1000} + ms};
}

std::optional<UtcDate> FieldReader::date_ddmmyy(std::size_t i) const {
  const std::string_view f = raw(i);
  if (f.empty()) return std::nullopt;
  if (f.size() != 6 || !all_digits(f)) fail(i, "date", fmt::format("\"{}\" is not ddmmyy", f));
  const int d = two_digits(f, 0);
  const int m = two_digits(f, 2);
  const int y = two_digits(f, 4);
  if (d < 1 || d > 31 || m < 1 || m > 12) {
    fail(i, "date", fmt::format("\"{}\" is not a date", f));
  }
  return UtcDate{y >= 80 ? 1900 + y : 2000 + y, m, d};
}

}  // namespace cavemap::protocol::nmea
