#pragma once
// One spdlog logger per subsystem ("core", "sonar", "rov", "tether", "gps", "log", "map",
// "pose", "api"), all sharing one configured sink. Messages name their subsystem, so lines read
// "[sonar] head silent for 3.0 s, back to handshake".

#include <memory>
#include <string>
#include <string_view>

#include <spdlog/logger.h>

namespace cavemap::log {

enum class Style {
  terminal,  // timestamps, colour when stderr is a terminal
  plain,     // timestamps, no colour (files, pipes)
  journal,   // systemd journal: "<6>[sonar] ..." priority prefixes, no timestamps, no colour
};

// JOURNAL_STREAM set (we run under systemd with stderr to the journal) -> journal; else terminal.
[[nodiscard]] Style style_from_environment();

// Parses "trace", "debug", "info", "warn", "error", "critical", "off".
[[nodiscard]] bool parse_level(std::string_view text, spdlog::level::level_enum& out);

// Applies to every logger, existing and future. Safe to call again (e.g. after reading config).
void configure(spdlog::level::level_enum level, Style style);

// The logger for a subsystem, created on first use.
[[nodiscard]] std::shared_ptr<spdlog::logger> get(std::string_view subsystem);

}  // namespace cavemap::log
