#pragma once
// The log levels' names (log.hpp's parse_level, the log_level key), apart from log.hpp so that
// the loggers' many users do not include the table.

#include <spdlog/common.h>

#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::log {

// The levels' names, as --log-level and the log_level key spell them.
inline constexpr EnumNames<spdlog::level::level_enum, 7> kLevelNames{{{
    {spdlog::level::trace, "trace"},
    {spdlog::level::debug, "debug"},
    {spdlog::level::info, "info"},
    {spdlog::level::warn, "warn"},
    {spdlog::level::err, "error"},
    {spdlog::level::critical, "critical"},
    {spdlog::level::off, "off"},
}}};

}  // namespace cavemap::log
