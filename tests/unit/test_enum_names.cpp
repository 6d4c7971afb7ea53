#include <gtest/gtest.h>

#include <set>
#include <string_view>

#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/common/enum_names.hpp"
#include "cavemap/protocol/records/device.hpp"
#include "cavemap/protocol/records/sonar.hpp"
#include "cavemap/protocol/seanet/message.hpp"

#include <nlohmann/json.hpp>

using namespace cavemap;
using cavemap::protocol::ConfigError;
using cavemap::protocol::ConfigNode;

namespace {

enum class Colour { red, green, blue };
constexpr EnumNames<Colour, 2> kPartialNames{{{{Colour::red, "red"}, {Colour::green, "green"}}}};

// Every table: each value's name reads back as that value, and no name is used twice.
template <class E, std::size_t N>
void expect_round_trip(const EnumNames<E, N>& names) {
  std::set<std::string_view> seen;
  for (const auto& e : names.entries) {
    EXPECT_TRUE(seen.insert(e.name).second) << e.name << " twice";
    EXPECT_EQ(names.value(names.name(e.value)), e.value) << e.name;
  }
}

}  // namespace

TEST(EnumNames, NamesAndValuesBothWays) {
  EXPECT_EQ(kPartialNames.name(Colour::green), "green");
  EXPECT_EQ(kPartialNames.value("red"), Colour::red);
  EXPECT_FALSE(kPartialNames.value("Red")) << "names are exact";
  EXPECT_FALSE(kPartialNames.value(""));
  EXPECT_EQ(kPartialNames.name(Colour::blue), "?") << "a value the table lacks";
  const auto all = kPartialNames.names();
  EXPECT_EQ(all[0], "red");
  EXPECT_EQ(all[1], "green");
  static_assert(kPartialNames.name(Colour::red) == "red", "usable at compile time");
  static_assert(kPartialNames.names_each_value_once(2));
  static_assert(!kPartialNames.names_each_value_once(3), "blue has no name");
  constexpr EnumNames<Colour, 2> kTwiceRed{{{{Colour::red, "red"}, {Colour::red, "rouge"}}}};
  static_assert(!kTwiceRed.names_each_value_once(2), "red twice, green never");
}

TEST(EnumNames, TheProtocolsTablesRoundTrip) {
  expect_round_trip(protocol::kSonarOrientationNames);
  expect_round_trip(protocol::seanet::kNibbleOrderNames);
  EXPECT_EQ(protocol::to_string(protocol::SonarOrientation::vertical_fore_aft),
            "vertical_fore_aft");
  expect_round_trip(protocol::kDeviceStateNames);
  expect_round_trip(protocol::acqlog::kRawDirectionNames);
  // As STATUS, the device events' JSON and the raw channels' topics spell them.
  EXPECT_EQ(protocol::to_string(protocol::DeviceState::handshaking), "handshaking");
  EXPECT_EQ(protocol::to_string(protocol::DeviceState::error), "error");
  EXPECT_EQ(protocol::acqlog::raw_topic("sonar", protocol::acqlog::RawDirection::tx), "/sonar/tx");
}

TEST(EnumNames, AConfigurationReadsANameAndRefusesOthersNamingThemAll) {
  const nlohmann::json good = {{"orientation", "vertical_athwartships"}};
  ConfigNode node(good, "mounting");
  EXPECT_EQ(node.get_enum("orientation", protocol::SonarOrientation::horizontal,
                          protocol::kSonarOrientationNames),
            protocol::SonarOrientation::vertical_athwartships);
  const nlohmann::json empty = nlohmann::json::object();
  ConfigNode defaults(empty, "mounting");
  EXPECT_EQ(defaults.get_enum("orientation", protocol::SonarOrientation::vertical_fore_aft,
                              protocol::kSonarOrientationNames),
            protocol::SonarOrientation::vertical_fore_aft);
  const nlohmann::json bad = {{"orientation", "sideways"}};
  ConfigNode wrong(bad, "mounting");
  try {
    (void)wrong.get_enum("orientation", protocol::SonarOrientation::horizontal,
                         protocol::kSonarOrientationNames);
    FAIL() << "accepted \"sideways\"";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("mounting.orientation"), std::string::npos) << what;
    EXPECT_NE(what.find("sideways"), std::string::npos) << what;
    EXPECT_NE(what.find("horizontal, vertical_athwartships, vertical_fore_aft"), std::string::npos)
        << what;
  }
}
