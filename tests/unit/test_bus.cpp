#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cavemap/drivers/bus.hpp"

using namespace cavemap;

namespace {
protocol::Record aux(std::string text) {
  protocol::SonarAux a;
  a.data.assign(text.begin(), text.end());
  return a;
}
}  // namespace

TEST(Bus, FansOutInSubscriptionOrder) {
  drivers::Bus bus;
  std::vector<std::string> seen;
  bus.subscribe([&](std::string_view dev, const protocol::Record&) {
    seen.push_back("a:" + std::string(dev));
  });
  bus.subscribe([&](std::string_view dev, const protocol::Record&) {
    seen.push_back("b:" + std::string(dev));
  });
  bus.publish("sonar", aux("x"));
  EXPECT_EQ(seen, (std::vector<std::string>{"a:sonar", "b:sonar"}));
  EXPECT_EQ(bus.published(), 1u);
}

TEST(Bus, UnsubscribeStopsDelivery) {
  drivers::Bus bus;
  int n = 0;
  const auto id = bus.subscribe([&](std::string_view, const protocol::Record&) { ++n; });
  bus.publish("gps", aux("1"));
  bus.unsubscribe(id);
  bus.publish("gps", aux("2"));
  EXPECT_EQ(n, 1);
  bus.unsubscribe(12345);  // unknown ids are ignored
}

TEST(Bus, HandlersMaySubscribeAndUnsubscribeWhilePublishing) {
  drivers::Bus bus;
  int first = 0, added = 0, second = 0;
  drivers::Bus::SubscriptionId second_id = 0;
  bus.subscribe([&](std::string_view, const protocol::Record&) {
    ++first;
    // Many subscriptions force the storage to grow while this handler runs.
    for (int i = 0; i < 100; ++i) {
      bus.subscribe([&](std::string_view, const protocol::Record&) { ++added; });
    }
    bus.unsubscribe(second_id);
  });
  second_id = bus.subscribe([&](std::string_view, const protocol::Record&) { ++second; });
  bus.publish("rov", aux("x"));
  EXPECT_EQ(first, 1);
  EXPECT_EQ(second, 0);  // unsubscribed before its turn
  EXPECT_EQ(added, 0);   // new subscribers see the next record, not this one
}

TEST(Bus, NestedPublishIsDelivered) {
  drivers::Bus bus;
  std::vector<std::string> seen;
  bus.subscribe([&](std::string_view dev, const protocol::Record&) {
    seen.emplace_back(dev);
    if (dev == "sonar") bus.publish("derived", aux("y"));
  });
  bus.publish("sonar", aux("x"));
  EXPECT_EQ(seen, (std::vector<std::string>{"sonar", "derived"}));
}
