#pragma once
// One framed NMEA sentence split into its address and fields, and typed reads of those fields
// that name the sentence, the field number and what was wrong when they fail.
//
// Tolerance (docs/protocols/nmea-kcf.md, "NMEA 0183 framing", "Receiver quirks"): empty fields are
// "no data" (nullopt), fields missing at the end read as empty, every talker ID is accepted and
// kept as data. Malformed values (a letter in a number, minutes of 60, hour 25) are errors: a
// receiver that sends them is broken, and a made-up position is worse than none.

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/protocol/common/bytes.hpp"
#include "cavemap/protocol/common/decoder.hpp"
#include "cavemap/protocol/records/gnss.hpp"

namespace cavemap::protocol::nmea {

struct Sentence {
  std::string_view text;      // "$GPGGA,...*7D", without the line ending
  std::string_view address;   // "GPGGA", "PKCFR"
  std::string_view talker;    // "GP"; empty for proprietary sentences
  std::string_view type;      // "GGA"; for proprietary sentences the whole address ("PKCFR")
  bool proprietary = false;   // `$P` + manufacturer
  bool encapsulated = false;  // starts with `!` (AIS and other encapsulation sentences)
  std::vector<std::string_view> fields;  // after the address; fields[0] is NMEA field 1

  [[nodiscard]] std::string_view field(std::size_t i) const {
    return i < fields.size() ? fields[i] : std::string_view{};
  }
};

// Splits a frame from NmeaFramer (checksum already verified). Views point into `frame`.
[[nodiscard]] tl::expected<Sentence, DecodeError> split(Bytes frame);

// Thrown by FieldReader, caught at the decoder's boundary and turned into a DecodeError.
class FieldError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Typed reads of a sentence's fields. Indices are 0-based into Sentence::fields; messages use
// NMEA's 1-based field numbers: "GGA field 6 (quality): \"x\" is not an integer".
class FieldReader {
 public:
  explicit FieldReader(const Sentence& s) : s_(s) {}

  [[nodiscard]] std::string_view raw(std::size_t i) const { return s_.field(i); }
  [[nodiscard]] bool empty(std::size_t i) const { return s_.field(i).empty(); }
  // number() and letter() may be called for their check alone (a unit letter, an unused field).
  std::optional<double> number(std::size_t i, std::string_view what) const;
  // A number within [min, max].
  [[nodiscard]] std::optional<double> number(std::size_t i, std::string_view what, double min,
                                             double max) const;
  [[nodiscard]] std::optional<int> integer(std::size_t i, std::string_view what, int min,
                                           int max) const;
  // One character out of `allowed`.
  std::optional<char> letter(std::size_t i, std::string_view what, std::string_view allowed) const;
  // ddmm.mmmm at i with N/S at i + 1 (dddmm.mmmm with E/W for longitude); degrees, S/W < 0.
  [[nodiscard]] std::optional<double> latitude(std::size_t i) const;
  [[nodiscard]] std::optional<double> longitude(std::size_t i) const;
  // hhmmss[.s...] UTC.
  [[nodiscard]] std::optional<UtcTimeOfDay> time(std::size_t i) const;
  // ddmmyy (RMC): two-digit years 80..99 are 1980..1999, 00..79 are 2000..2079.
  [[nodiscard]] std::optional<UtcDate> date_ddmmyy(std::size_t i) const;

  [[noreturn]] void fail(std::size_t i, std::string_view what, std::string_view why) const;

 private:
  [[nodiscard]] std::optional<double> coordinate(std::size_t i, std::string_view what,
                                                 int max_degrees, char positive,
                                                 char negative) const;
  const Sentence& s_;
};

// Parses a decimal number as NMEA writes it ("-12.37", "0045.5"); nullopt for anything else.
[[nodiscard]] std::optional<double> parse_decimal(std::string_view text);

}  // namespace cavemap::protocol::nmea
