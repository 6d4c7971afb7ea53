#pragma once
// Times in the log tools: UTC nanoseconds shown as ISO 8601, and --from/--to arguments.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace cavemap::tools {

// "2026-12-12T20:50:44.123Z"
[[nodiscard]] std::string format_utc(std::uint64_t utc_ns);

// A time given on the command line: seconds from the start of the log ("90", "90.5",
// "1:30", "1:02:03.5") or an absolute UTC time ("2026-12-12T20:50:44Z", fraction allowed).
// Returns UTC ns, or nullopt if the text is neither.
[[nodiscard]] std::optional<std::uint64_t> parse_time_spec(std::string_view text,
                                                           std::uint64_t log_start_ns);

}  // namespace cavemap::tools
