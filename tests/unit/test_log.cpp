#include <gtest/gtest.h>

#include "cavemap/protocol/common/log.hpp"

using namespace cavemap;

TEST(Log, ParsesLevels) {
  spdlog::level::level_enum l{};
  EXPECT_TRUE(log::parse_level("debug", l));
  EXPECT_EQ(l, spdlog::level::debug);
  EXPECT_TRUE(log::parse_level("error", l));
  EXPECT_EQ(l, spdlog::level::err);
  EXPECT_FALSE(log::parse_level("loud", l));
}

TEST(Log, JournalStyleHasPriorityPrefixAndNoTimestamp) {
  log::configure(spdlog::level::info, log::Style::journal);
  testing::internal::CaptureStderr();
  log::get("sonar")->warn("head silent");
  log::get("sonar")->info("hello");
  log::get("sonar")->debug("hidden");
  const std::string out = testing::internal::GetCapturedStderr();
  EXPECT_EQ(out, "<4>[sonar] head silent\n<6>[sonar] hello\n");
  log::configure(spdlog::level::info, log::Style::plain);
}

TEST(Log, PlainStyleHasNoColour) {
  log::configure(spdlog::level::info, log::Style::plain);
  testing::internal::CaptureStderr();
  log::get("core")->error("x");
  const std::string out = testing::internal::GetCapturedStderr();
  EXPECT_EQ(out.find('\x1b'), std::string::npos);
  EXPECT_NE(out.find("[core] x"), std::string::npos);
}
