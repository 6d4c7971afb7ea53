// cavemapd as a black box: the pose estimator's section of STATUS and the `pose` command.
#include <gtest/gtest.h>

#include "daemon_process.hpp"

using namespace cavemap;
using namespace std::chrono_literals;

TEST(PoseDaemon, StatusAndPoseShowTheStateTheAnchorAndTheCounts) {
  test::DaemonProcess d;
  ASSERT_TRUE(d.start(
      {{"log_level", "debug"},
       {"pose", {{"anchor", {{"lat_deg", 36.0455}, {"lon_deg", 14.1945}, {"height_m", 38.4}}}}}}))
      << d.error();
  auto client = d.connect();
  ASSERT_TRUE(client) << d.output();
  auto status = client->request({{"cmd", "status"}}, "STATUS");
  ASSERT_TRUE(status);
  ASSERT_TRUE(status->contains("pose")) << status->dump();
  const nlohmann::json& pose = (*status)["pose"];
  EXPECT_EQ(pose["anchor"]["source"], "config");
  EXPECT_DOUBLE_EQ(pose["anchor"]["lat_deg"].get<double>(), 36.0455);
  EXPECT_EQ(pose["state"]["known"], false);
  EXPECT_EQ(pose["state"]["reason"], "no_tether");  // anchored, but no devices on this machine
  EXPECT_EQ(pose["rays"]["placed"], 0);

  auto reply = client->request({{"cmd", "pose"}}, "POSE");
  ASSERT_TRUE(reply);
  EXPECT_EQ((*reply)["tether_mode"], "detect");
  EXPECT_TRUE((*reply)["channels"].contains("depth"));
  EXPECT_EQ(d.stop(), 0);
  EXPECT_NE(d.output().find("[pose] stopped"), std::string::npos) << d.output();
}

TEST(PoseDaemon, DisabledMeansNoSectionAndNoCommand) {
  test::DaemonProcess d;
  ASSERT_TRUE(d.start({{"pose", {{"enabled", false}}}})) << d.error();
  auto client = d.connect();
  ASSERT_TRUE(client) << d.output();
  auto status = client->request({{"cmd", "status"}}, "STATUS");
  ASSERT_TRUE(status);
  EXPECT_FALSE(status->contains("pose"));
  EXPECT_TRUE(client->request({{"cmd", "pose"}}, "ERROR"));
  EXPECT_EQ(d.stop(), 0);
}
