// Head parameters from physical settings (docs/protocols/seanet.md §4 "Computing parameters", §7).

#include <gtest/gtest.h>

#include "cavemap/protocol/seanet/head_params.hpp"
#include "cavemap/protocol/seanet/message.hpp"

using namespace cavemap::protocol::seanet;

TEST(SeanetHeadParams, BinLengthFromAdInterval) {
  // §7's table: the two real heads at 1500 m/s.
  EXPECT_NEAR(bin_length_for(133, 1500.0), 0.06384, 1e-12);
  EXPECT_NEAR(bin_length_for(33, 1500.0), 0.01584, 1e-12);
  EXPECT_NEAR(bin_length_for(141, 1500.0) * 90, 6.09, 0.01);   // micron_driver_ros template
  EXPECT_NEAR(bin_length_for(26, 1500.0) * 815, 10.17, 0.01);  // SONIA template
}

TEST(SeanetHeadParams, RangeScaleBearingsAndPulseLength) {
  EXPECT_EQ(range_scale_for(50.0), 500);
  EXPECT_EQ(range_scale_for(6.0), 60);
  EXPECT_DOUBLE_EQ(range_m_of(500), 50.0);
  EXPECT_DOUBLE_EQ(range_m_of(0x4000 | 100), 10 * 0.3048);  // units 1: feet
  EXPECT_DOUBLE_EQ(range_m_of(0xC000 | 100), 10 * 0.9144);  // units 3: yards
  EXPECT_EQ(bearing_from_degrees(-80.0), 1778);             // the 2017 DST's limits
  EXPECT_EQ(bearing_from_degrees(80.0), 4622);
  EXPECT_EQ(bearing_from_degrees(-45.0), 2400);  // the 2005 head's limits
  EXPECT_EQ(bearing_from_degrees(45.0), 4000);
  EXPECT_EQ(bearing_from_degrees(0.0), 3200);
  EXPECT_EQ(bearing_from_degrees(90.0), 4800);  // right 90 (§6)
  EXPECT_EQ(bearing_from_degrees(-90.0), 1600);
  EXPECT_EQ(bearing_from_degrees(180.0), 0);  // astern
  EXPECT_EQ(bearing_from_degrees(-180.0), 0);
  EXPECT_EQ(pulse_length_for(50.0), 150);
  EXPECT_EQ(pulse_length_for(1.0), 50);     // clamped up
  EXPECT_EQ(pulse_length_for(300.0), 350);  // clamped down
}

TEST(SeanetHeadParams, SettingsOfThe2017DstGiveItsCommandFields) {
  HeadSettings s;
  s.range_m = 50.0;
  s.bins = 794;
  s.continuous = false;
  s.left_limit_deg = -80.0;
  s.right_limit_deg = 80.0;
  s.step = 32;
  s.invert = true;
  s.gain = 58.0 / 210.0;
  auto plan = plan_head_command(s, /*dst=*/true);
  ASSERT_TRUE(plan) << plan.error();
  const HeadCommand& c = plan->command;
  EXPECT_EQ(c.hd_ctrl, 0x238D);  // the real head's reported HdCtrl (§12)
  EXPECT_EQ(c.hd_type, 0x11);
  EXPECT_EQ(c.tx_n[0], 0x05333333u);  // 650 kHz
  EXPECT_EQ(c.range_scale, 500);
  EXPECT_EQ(c.left_limit, 1778);
  EXPECT_EQ(c.right_limit, 4622);
  EXPECT_EQ(c.step, 32);
  EXPECT_EQ(c.igain[0], 58);
  EXPECT_EQ(c.slope[0], 100);  // ENSTA's DST default
  EXPECT_EQ(c.nbins, 794);
  // §4: 2R / (N c) = 131.2 units; rounded up to cover the range (the real head used 133).
  EXPECT_EQ(c.ad_interval, 132);
  EXPECT_GE(plan->covered_range_m, 50.0);
  EXPECT_NEAR(plan->bin_length_m, 132 * 640e-9 * 750, 1e-12);
  EXPECT_TRUE(plan->notes.empty());
  EXPECT_EQ(c.v3b, v3b::kWithGainBlock);
  EXPECT_EQ(c.v3b_block.igain[1], 58);
  EXPECT_EQ(c.mo_time, 25);
  EXPECT_EQ(c.max_ad_buf, 1000);
  EXPECT_EQ(c.minor_axis, 1600);
  EXPECT_EQ(c.major_axis, 1);
}

TEST(SeanetHeadParams, DefaultsAreAContinuousEightBitScan) {
  auto plan = plan_head_command(HeadSettings{}, false);
  ASSERT_TRUE(plan);
  const HeadCommand& c = plan->command;
  EXPECT_EQ(c.hd_ctrl, hd_ctrl::kRaw | hd_ctrl::kHasMot | hd_ctrl::kReplyAsl | hd_ctrl::kAdc8On |
                           hd_ctrl::kCont | hd_ctrl::kScanRight | hd_ctrl::kChan2);
  EXPECT_EQ(c.hd_type, 0x02);
  EXPECT_EQ(c.slope[0], 125);     // ENSTA's non-DST default
  EXPECT_EQ(plan->nbins, 400);    // 20 m at 5 cm
  EXPECT_EQ(c.ad_interval, 105);  // 104.17 rounded up
  EXPECT_EQ(c.ad_span, 77);       // 24 dB (§4 "typical")
  EXPECT_EQ(c.ad_low, 41);        // 13 dB
  EXPECT_EQ(c.igain[0], 84);      // 0.4 * 210
}

TEST(SeanetHeadParams, BinCountIsClampedToTheHeadAndNoted) {
  HeadSettings s;
  s.range_m = 100.0;
  s.resolution_m = 0.05;  // 2000 bins
  auto imaging = plan_head_command(s, false);
  ASSERT_TRUE(imaging);
  EXPECT_EQ(imaging->nbins, kMaxBinsImaging);
  ASSERT_EQ(imaging->notes.size(), 1u);
  EXPECT_NE(imaging->notes[0].find("2000 bins exceed"), std::string::npos);
  auto dst = plan_head_command(s, true);
  ASSERT_TRUE(dst);
  EXPECT_EQ(dst->nbins, kMaxBinsDst);
  EXPECT_GE(dst->covered_range_m, 100.0);
}

TEST(SeanetHeadParams, AdIntervalHasAFloorOfFiveAndFewerBinsThenCoverTheRange) {
  HeadSettings s;
  s.range_m = 1.0;
  s.bins = 1000;
  auto plan = plan_head_command(s, true);
  ASSERT_TRUE(plan);
  EXPECT_EQ(plan->ad_interval, 5);
  EXPECT_EQ(plan->nbins, 417);  // ceil(1 m / 2.4 mm)
  EXPECT_GE(plan->covered_range_m, 1.0);
  EXPECT_FALSE(plan->notes.empty());
}

TEST(SeanetHeadParams, FourBitDataGetsAnEvenBinCount) {
  HeadSettings s;
  s.adc8 = false;
  s.bins = 201;
  auto plan = plan_head_command(s, false);
  ASSERT_TRUE(plan);
  EXPECT_EQ(plan->nbins, 202);
  EXPECT_EQ(plan->command.hd_ctrl & hd_ctrl::kAdc8On, 0);
  s.bins = 800;
  EXPECT_EQ(plan_head_command(s, false)->nbins, 800);
}

TEST(SeanetHeadParams, StareAndSixtySixByteForm) {
  HeadSettings s;
  s.stare = true;
  s.left_limit_deg = 10.0;
  s.right_limit_deg = 10.0;  // equal limits are fine when staring
  s.v3b_block = false;
  auto plan = plan_head_command(s, false);
  ASSERT_TRUE(plan) << plan.error();
  EXPECT_NE(plan->command.hd_ctrl & hd_ctrl::kStareLLim, 0);
  EXPECT_EQ(plan->command.hd_ctrl & hd_ctrl::kCont, 0);
  EXPECT_EQ(plan->command.v3b, v3b::kNormal);
  EXPECT_EQ(encode_head_command(plan->command).size(), 66u);
}

TEST(SeanetHeadParams, ImpossibleSettingsAreErrorsNamingTheSetting) {
  auto error_of = [](HeadSettings s) {
    auto p = plan_head_command(s, false);
    return p ? std::string("ok") : p.error();
  };
  HeadSettings s;
  s.range_m = 0.0;
  EXPECT_NE(error_of(s).find("range 0 m"), std::string::npos);
  s = {};
  s.range_m = 2000.0;
  EXPECT_NE(error_of(s).find("range 2000 m"), std::string::npos);
  s = {};
  s.speed_of_sound_mps = 340.0;
  EXPECT_NE(error_of(s).find("speed of sound 340"), std::string::npos);
  s = {};
  s.resolution_m = 0.0;
  EXPECT_NE(error_of(s).find("resolution 0 m"), std::string::npos);
  s = {};
  s.bins = 0;
  EXPECT_NE(error_of(s).find("bins 0"), std::string::npos);
  s = {};
  s.gain = 1.5;
  EXPECT_NE(error_of(s).find("gain 1.5"), std::string::npos);
  s = {};
  s.step = 0;
  EXPECT_NE(error_of(s).find("step 0"), std::string::npos);
  s = {};
  s.continuous = false;
  s.left_limit_deg = 30.0;
  s.right_limit_deg = 30.0;
  EXPECT_NE(error_of(s).find("sector limits are equal"), std::string::npos);
}
