#include "cavemap/protocol/common/log.hpp"
#include "cavemap/protocol/common/log_levels.hpp"

#include <cstdlib>
#include <mutex>
#include <vector>

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace cavemap::log {
namespace {

// "<N>" syslog priority prefix, which journald strips and turns into the entry's priority
// (sd-daemon(3), SyslogLevelPrefix=yes by default).
class PriorityFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    const char* p = "<6>";
    switch (msg.level) {
      case spdlog::level::trace:
      case spdlog::level::debug:
        p = "<7>";
        break;
      case spdlog::level::info:
        p = "<6>";
        break;
      case spdlog::level::warn:
        p = "<4>";
        break;
      case spdlog::level::err:
        p = "<3>";
        break;
      case spdlog::level::critical:
        p = "<2>";
        break;
      default:
        break;
    }
    dest.append(p, p + 3);
  }
  [[nodiscard]] std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<PriorityFlag>();
  }
};

struct State {
  std::mutex mutex;
  spdlog::sink_ptr sink;
  spdlog::level::level_enum level = spdlog::level::info;
  Style style = Style::terminal;
};

State& state() {
  static State s;
  return s;
}

spdlog::sink_ptr make_sink(Style style) {
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>(
      style == Style::terminal ? spdlog::color_mode::automatic : spdlog::color_mode::never);
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  if (style == Style::journal) {
    formatter->add_flag<PriorityFlag>('*').set_pattern("%*[%n] %v");
  } else {
    formatter->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%-5l%$ [%n] %v");
  }
  sink->set_formatter(std::move(formatter));
  return sink;
}

}  // namespace

Style style_from_environment() {
  return std::getenv("JOURNAL_STREAM") != nullptr ? Style::journal : Style::terminal;
}

bool parse_level(std::string_view text, spdlog::level::level_enum& out) {
  const auto level = kLevelNames.value(text);
  if (level) out = *level;
  return level.has_value();
}

void configure(spdlog::level::level_enum level, Style style) {
  State& s = state();
  std::lock_guard lock(s.mutex);
  s.sink = make_sink(style);
  s.level = level;
  s.style = style;
  spdlog::apply_all([&](const std::shared_ptr<spdlog::logger>& logger) {
    logger->sinks().assign(1, s.sink);
    logger->set_level(level);
    logger->flush_on(spdlog::level::warn);
  });
}

std::shared_ptr<spdlog::logger> get(std::string_view subsystem) {
  std::string name(subsystem);
  if (auto existing = spdlog::get(name)) return existing;
  State& s = state();
  std::lock_guard lock(s.mutex);
  if (auto existing = spdlog::get(name)) return existing;  // created while we waited
  if (!s.sink) s.sink = make_sink(s.style);
  auto logger = std::make_shared<spdlog::logger>(name, s.sink);
  logger->set_level(s.level);
  logger->flush_on(spdlog::level::warn);
  spdlog::register_logger(logger);
  return logger;
}

}  // namespace cavemap::log
