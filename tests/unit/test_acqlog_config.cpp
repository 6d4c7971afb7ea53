// Config section acquisition_log: defaults, every key, and errors that name the key.
#include <gtest/gtest.h>

#include "cavemap/daemon/config.hpp"

using cavemap::daemon::parse_config;

TEST(AcquisitionLogConfig, DefaultsAndEveryKey) {
  auto d = parse_config("{}");
  ASSERT_TRUE(d) << d.error();
  EXPECT_TRUE(d->acquisition_log.enabled);
  EXPECT_EQ(d->acquisition_log.directory, "logs");
  EXPECT_EQ(d->acquisition_log.flush_interval.count(), 200);
  EXPECT_EQ(d->acquisition_log.fsync_interval.count(), 1000);
  EXPECT_EQ(d->acquisition_log.rotate_bytes, std::uint64_t{1024} << 20);
  EXPECT_EQ(d->acquisition_log.rotate_interval.count(), 3600);
  EXPECT_EQ(d->acquisition_log.min_free_bytes, std::uint64_t{64} << 20);

  auto c = parse_config(R"({"acquisition_log": {"enabled": false, "directory": "/srv/logs",
      "flush_interval_ms": 100, "fsync_interval_ms": 500, "rotate_mb": 10,
      "rotate_interval_s": 60, "queue_mb": 2, "low_space_warn_mb": 100, "min_free_mb": 10,
      "decoded": false}})");
  ASSERT_TRUE(c) << c.error();
  const auto& a = c->acquisition_log;
  EXPECT_FALSE(a.enabled);
  EXPECT_EQ(a.directory, "/srv/logs");
  EXPECT_EQ(a.flush_interval.count(), 100);
  EXPECT_EQ(a.fsync_interval.count(), 500);
  EXPECT_EQ(a.rotate_bytes, std::uint64_t{10} << 20);
  EXPECT_EQ(a.rotate_interval.count(), 60);
  EXPECT_EQ(a.queue_bytes, std::size_t{2} << 20);
  EXPECT_EQ(a.low_space_warn_bytes, std::uint64_t{100} << 20);
  EXPECT_EQ(a.min_free_bytes, std::uint64_t{10} << 20);
  EXPECT_FALSE(a.decoded);
}

TEST(AcquisitionLogConfig, ErrorsNameTheKey) {
  auto expect_error = [](const char* text, const char* needle) {
    auto c = parse_config(text);
    ASSERT_FALSE(c) << text;
    EXPECT_NE(c.error().find(needle), std::string::npos) << c.error();
  };
  expect_error(R"({"acquisition_log": {"flush_ms": 1}})", "acquisition_log.flush_ms");
  expect_error(R"({"acquisition_log": {"flush_interval_ms": 5}})",
               "acquisition_log.flush_interval_ms");
  expect_error(R"({"acquisition_log": {"flush_interval_ms": 500, "fsync_interval_ms": 100}})",
               "acquisition_log.fsync_interval_ms: must not be shorter");
  expect_error(R"({"acquisition_log": {"directory": ""}})", "acquisition_log.directory");
  expect_error(R"({"acquisition_log": {"rotate_mb": 0}})", "acquisition_log.rotate_mb");
  expect_error(R"({"acquisition_log": {"low_space_warn_mb": 10, "min_free_mb": 20}})",
               "acquisition_log.low_space_warn_mb: must not be below min_free_mb");
  expect_error(R"({"acquisition_log": {"decoded": "yes"}})", "acquisition_log.decoded");
}
