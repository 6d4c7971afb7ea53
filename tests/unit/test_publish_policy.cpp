// When the map worker publishes (PublishPolicy) and the delay figures of the ray path
// (DelayWindow): on change, no sooner than the minimum interval, backing off with the cost of
// a publication; delays counted from each ping's receive time, bounded memory.
#include <gtest/gtest.h>

#include <chrono>
#include <limits>
#include <thread>

#include "cavemap/daemon/publish_policy.hpp"
#include "cavemap/mapping/delay_window.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
using daemon::PublishPolicy;

namespace {

std::int64_t utc_ns(std::chrono::system_clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

}  // namespace

TEST(PublishPolicy, PublishesOnChangeAtMostEveryMinimumInterval) {
  PublishPolicy policy(10ms);
  const auto t0 = PublishPolicy::clock::now();
  EXPECT_FALSE(policy.due(t0));  // nothing changed
  policy.integrated(0);
  EXPECT_TRUE(policy.due(t0));  // the first change: at once
  policy.published(t0, 100us);
  EXPECT_FALSE(policy.changed());
  policy.integrated(0);
  EXPECT_FALSE(policy.due(t0 + 5ms));
  EXPECT_TRUE(policy.due(t0 + 10ms));
  EXPECT_EQ(policy.next_allowed(), t0 + 10ms);
  EXPECT_EQ(policy.interval(), PublishPolicy::clock::duration(10ms));
}

TEST(PublishPolicy, AnExpensivePublicationSpacesTheNextOnes) {
  PublishPolicy policy(10ms);
  const auto t0 = PublishPolicy::clock::now();
  policy.mark_changed();
  policy.published(t0, 2ms);  // a large map: 2 ms of CPU a publication
  EXPECT_EQ(policy.interval(), PublishPolicy::clock::duration(2ms * PublishPolicy::kCostRatio));
  policy.mark_changed();
  EXPECT_FALSE(policy.due(t0 + 39ms));
  EXPECT_TRUE(policy.due(t0 + 40ms));
  policy.published(t0 + 40ms, 50us);  // cheap again: back to the minimum
  EXPECT_EQ(policy.interval(), PublishPolicy::clock::duration(10ms));
}

TEST(PublishPolicy, CountsEachRayFromItsPingToThePublication) {
  PublishPolicy policy(10ms);
  const auto now = std::chrono::system_clock::now();
  policy.integrated(utc_ns(now - 30ms));
  policy.integrated(utc_ns(now - 80ms));
  policy.integrated(utc_ns(now + 1s));   // a clock not this one's: no delay
  policy.integrated(utc_ns(now - 24h));  // a replayed ray: not a live delay
  mapping::DelayWindow window;
  policy.count_delays(now, window);
  const mapping::DelayFigures f = window.figures();
  EXPECT_EQ(f.count, 2u);
  EXPECT_NEAR(f.max_ms, 80.0, 1e-3);
  EXPECT_NEAR(f.p50_ms, 30.0, 1e-3);
  policy.count_delays(now, window);  // counted once
  EXPECT_EQ(window.figures().count, 2u);
}

TEST(DelayWindow, PercentilesOverTheLastItemsOnly) {
  mapping::DelayWindow w(100);
  EXPECT_EQ(w.figures().window, 0u);
  for (int i = 0; i < 100; ++i) w.add(1000.0);  // pushed out by what follows
  for (int i = 1; i <= 100; ++i) w.add(i);
  const mapping::DelayFigures f = w.figures();
  EXPECT_EQ(f.count, 200u);
  EXPECT_EQ(f.window, 100u);
  EXPECT_DOUBLE_EQ(f.p50_ms, 50.0);
  EXPECT_DOUBLE_EQ(f.p99_ms, 99.0);
  EXPECT_DOUBLE_EQ(f.max_ms, 100.0);
  w.add(std::numeric_limits<double>::quiet_NaN());  // ignored, not a figure
  EXPECT_EQ(w.figures().count, 200u);
}

TEST(PublishPolicy, ThreadCpuTimeCountsWorkNotSleep) {
  const auto cpu0 = PublishPolicy::thread_cpu_time();
  std::this_thread::sleep_for(50ms);
  const auto slept = PublishPolicy::thread_cpu_time() - cpu0;
  EXPECT_LT(slept, PublishPolicy::clock::duration(20ms));  // a sleep is not the writer's cost
  volatile double x = 0;
  const auto busy_until = PublishPolicy::clock::now() + 30ms;
  while (PublishPolicy::clock::now() < busy_until) x = x + 1.0;
  EXPECT_GT(PublishPolicy::thread_cpu_time() - cpu0, slept);
}
