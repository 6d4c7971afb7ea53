#include <gtest/gtest.h>

#include <limits>
#include <nlohmann/json.hpp>

#include "cavemap/protocol/common/config_reader.hpp"

using cavemap::protocol::ConfigError;
using cavemap::protocol::ConfigNode;
using nlohmann::json;

namespace {

// The message a read throws, or "" if it does not throw.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ConfigReader, ReadsTypedValuesWithDefaults) {
  const json j = {{"b", true}, {"i", 42}, {"d", 1.5}, {"s", "x"}, {"c", "odd"}};
  ConfigNode n(j, "root");
  EXPECT_TRUE(n.get_bool("b", false));
  EXPECT_EQ(n.get_int("i", 0, 0, 100), 42);
  EXPECT_DOUBLE_EQ(n.get_double("d", 0, 0, 10), 1.5);
  EXPECT_EQ(n.get_string("s", ""), "x");
  EXPECT_EQ(n.get_choice("c", "none", {"none", "odd", "even"}), "odd");
  EXPECT_EQ(n.get_int("missing", 7, 0, 10), 7);
  EXPECT_EQ(n.get_string("missing2", "dflt"), "dflt");
  EXPECT_NO_THROW(n.finish());
}

TEST(ConfigReader, IntegersAreAcceptedAsDoubles) {
  const json j = {{"d", 3}};
  ConfigNode n(j, "");
  EXPECT_DOUBLE_EQ(n.get_double("d", 0, 0, 10), 3.0);
}

TEST(ConfigReader, ErrorsNameTheKeyPath) {
  const json j = {{"a", {{"b", {{"baud", "fast"}, {"n", 11}, {"x", 1.5}, {"flag", 1}}}}}};
  ConfigNode root(j, "");
  ConfigNode a = root.child("a");
  ConfigNode b = a.child("b");
  EXPECT_EQ(error_of([&] { b.get_int("baud", 0, 0, 10); }),
            "a.b.baud: expected an integer, got \"fast\"");
  EXPECT_EQ(error_of([&] { b.get_int("n", 0, 0, 10); }), "a.b.n: 11 is out of range (0..10)");
  EXPECT_EQ(error_of([&] { b.get_int("x", 0, 0, 10); }), "a.b.x: expected an integer, got 1.5");
  EXPECT_EQ(error_of([&] { b.get_bool("flag", false); }),
            "a.b.flag: expected true or false, got 1");
}

TEST(ConfigReader, UnknownKeysAreRejected) {
  const json j = {{"known", 1}, {"typo", 2}};
  ConfigNode n(j, "devices.sonar");
  (void)n.get_int("known", 0, 0, 5);
  EXPECT_EQ(error_of([&] { n.finish(); }), "devices.sonar.typo: unknown key");
}

TEST(ConfigReader, ChoiceListsTheAlternatives) {
  const json j = {{"parity", "mark"}};
  ConfigNode n(j, "p");
  EXPECT_EQ(error_of([&] {
              n.get_choice("parity", "none", {"none", "odd", "even"});
            }),
            "p.parity: \"mark\" is not one of none, odd, even");
}

TEST(ConfigReader, ChildMustBeAnObject) {
  const json j = {{"api", 5}};
  ConfigNode n(j, "");
  EXPECT_EQ(error_of([&] { (void)n.child("api"); }), "api: expected an object, got an integer");
  const json top = json::array();
  EXPECT_EQ(error_of([&] { ConfigNode bad(top, ""); }),
            "(top level): expected an object, got an array");
}

TEST(ConfigReader, MissingChildIsAnEmptyObject) {
  const json j = json::object();
  ConfigNode n(j, "");
  ConfigNode c = n.child("api");
  EXPECT_EQ(c.path(), "api");
  EXPECT_EQ(c.get_int("port", 4730, 0, 65535), 4730);
  EXPECT_NO_THROW(c.finish());
}

TEST(ConfigReader, HugeUnsignedIsOutOfRange) {
  const json j = {{"n", 18446744073709551615ULL}};
  ConfigNode n(j, "");
  EXPECT_EQ(error_of([&] { n.get_int("n", 0, 0, 10); }),
            "n: 18446744073709551615 is out of range (0..10)");
}

TEST(ConfigReader, NonFiniteAndOutOfRangeDoubles) {
  const json j = {{"d", -1.0}, {"e", std::numeric_limits<double>::infinity()}};
  ConfigNode n(j, "");
  EXPECT_EQ(error_of([&] { n.get_double("d", 0, 0, 10); }), "d: -1 is out of range (0..10)");
  EXPECT_FALSE(error_of([&] { n.get_double("e", 0, 0, 10); }).empty());
}

TEST(ConfigReader, OptionalDoubleAcceptsNull) {
  const json j = {{"v", nullptr}, {"w", 2.5}};
  ConfigNode n(j, "");
  EXPECT_FALSE(n.get_optional_double("v", 0, 10).has_value());
  EXPECT_DOUBLE_EQ(*n.get_optional_double("w", 0, 10), 2.5);
  EXPECT_FALSE(n.get_optional_double("absent", 0, 10).has_value());
  EXPECT_NO_THROW(n.finish());
}
