#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "cavemap/protocol/common/log.hpp"
#include "cavemap/protocol/common/log_throttle.hpp"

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

TEST(Log, RepeatedWarningsAreTheFirstTenThenEveryThousandth) {
  std::vector<std::uint64_t> logged;
  for (std::uint64_t n = 0; n <= 3000; ++n) {
    if (log::kRepeatedWarning.logs(n)) logged.push_back(n);
  }
  const std::vector<std::uint64_t> expected = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 1000, 2000, 3000};
  EXPECT_EQ(logged, expected);
  EXPECT_FALSE(log::kRepeatedWarning.counts(10));
  EXPECT_TRUE(log::kRepeatedWarning.counts(11));
}
