#include <gtest/gtest.h>

#include <limits>

#include "cavemap/protocol/api/port_file.hpp"
#include "cavemap/protocol/api/request.hpp"
#include "cavemap/protocol/api/slice_request.hpp"

using namespace cavemap::protocol::api;

TEST(ApiRequest, ParsesCommandAndBody) {
  auto r = parse_request(R"({"cmd":"slice","axis":"z","z":-3.5})", "");
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(r->cmd, "slice");
  EXPECT_EQ(r->body["axis"], "z");
}

TEST(ApiRequest, EveryMalformedRequestIsNamed) {
  EXPECT_EQ(parse_request("status", "").error(), "request is not valid JSON");
  EXPECT_EQ(parse_request("", "").error(), "request is not valid JSON");
  EXPECT_EQ(parse_request(R"({"cmd":"status"} trailing)", "").error(), "request is not valid JSON");
  EXPECT_EQ(parse_request("[]", "").error(), "request must be a JSON object");
  EXPECT_EQ(parse_request("\"cmd\"", "").error(), "request must be a JSON object");
  EXPECT_EQ(parse_request("{}", "").error(), "request has no \"cmd\" string");
  EXPECT_EQ(parse_request(R"({"cmd":1})", "").error(), "request has no \"cmd\" string");
}

TEST(ApiRequest, TokenIsCheckedWhenConfigured) {
  EXPECT_EQ(parse_request(R"({"cmd":"status"})", "k").error(), "a valid \"token\" is required");
  EXPECT_EQ(parse_request(R"({"cmd":"status","token":"x"})", "k").error(),
            "a valid \"token\" is required");
  EXPECT_EQ(parse_request(R"({"cmd":"status","token":5})", "k").error(),
            "a valid \"token\" is required");
  EXPECT_TRUE(parse_request(R"({"cmd":"status","token":"k"})", "k"));
  EXPECT_TRUE(parse_request(R"({"cmd":"status","token":"ignored"})", ""));
}

TEST(ApiRequest, TypedArguments) {
  const nlohmann::json b = {{"z", 2.5}, {"flag", true}, {"axis", "x"}, {"bad", "1"}};
  EXPECT_DOUBLE_EQ(*number_arg(b, "z", 0, -10, 10), 2.5);
  EXPECT_DOUBLE_EQ(*number_arg(b, "missing", 7, 0, 10), 7.0);
  EXPECT_EQ(number_arg(b, "z", 0, 3, 10).error(), "\"z\": 2.5 is out of range (3..10)");
  EXPECT_EQ(number_arg(b, "bad", 0, 0, 10).error(), "\"bad\" must be a number");
  EXPECT_TRUE(*bool_arg(b, "flag", false));
  EXPECT_EQ(bool_arg(b, "axis", false).error(), "\"axis\" must be true or false");
  EXPECT_EQ(*string_arg(b, "axis", "z"), "x");
  EXPECT_EQ(string_arg(b, "z", "").error(), "\"z\" must be a string");
}

// The slice request's arguments, as cavemapd and the fuzzer parse them.
TEST(SliceRequestArgs, ParsesEveryArgument) {
  auto a = parse_slice_request(nlohmann::json::parse(
      R"({"cmd":"slice","axis":"y","y":-2.5,"bounds":[-1,0,3,4.5],"factor":4,"reduce":"mean"})"));
  ASSERT_TRUE(a) << a.error();
  EXPECT_EQ(a->axis, SliceAxisArg::y);
  EXPECT_DOUBLE_EQ(a->position_m, -2.5);
  ASSERT_TRUE(a->bounds);
  EXPECT_EQ(*a->bounds, (std::array<double, 4>{-1, 0, 3, 4.5}));
  EXPECT_EQ(a->factor, 4);
  EXPECT_EQ(a->reduce, SliceReduceArg::mean);
  a = parse_slice_request(nlohmann::json::parse(R"({"axis":"x","position":1})"));
  ASSERT_TRUE(a) << a.error();
  EXPECT_EQ(a->axis, SliceAxisArg::x);
  EXPECT_FALSE(a->bounds);
  EXPECT_EQ(a->factor, 1);
  EXPECT_EQ(a->reduce, SliceReduceArg::max);
}

TEST(SliceRequestArgs, EveryBadArgumentIsNamed) {
  const std::vector<std::pair<const char*, const char*>> cases = {
      {R"({"position":0})", "\"axis\" is required"},
      {R"({"axis":"w","position":0})", "axis \"w\" is not \"x\", \"y\" or \"z\""},
      {R"({"axis":3,"position":0})", "\"axis\" must be a string"},
      {R"({"axis":"z"})", "\"position\" (metres along z) is required"},
      {R"({"axis":"z","position":0,"z":0})", "give the position once"},
      {R"({"axis":"z","position":"deep"})", "\"position\" must be a number"},
      {R"({"axis":"z","position":1e13})", "\"position\": 10000000000000 is out of range"},
      {R"({"axis":"z","position":0,"bounds":[1,2,3]})", "four numbers"},
      {R"({"axis":"z","position":0,"bounds":[1,2,3,"4"]})", "four numbers"},
      {R"({"axis":"z","position":0,"bounds":{"u":1}})", "four numbers"},
      {R"({"axis":"x","position":0,"bounds":[3,0,1,1]})",
       "bounds [3, 0, 1, 1] are not a box: want [y_min, z_min, y_max, z_max]"},
      {R"({"axis":"z","position":0,"bounds":[0,1,1,1]})", "not a box"},
      {R"({"axis":"z","position":0,"factor":0})", "\"factor\": 0 is out of range (1..1024)"},
      {R"({"axis":"z","position":0,"factor":-5})", "\"factor\": -5 is out of range"},
      {R"({"axis":"z","position":0,"factor":1025})", "\"factor\": 1025 is out of range"},
      {R"({"axis":"z","position":0,"factor":18446744073709551615})", "is out of range"},
      {R"({"axis":"z","position":0,"factor":1.5})", "\"factor\" must be an integer"},
      {R"({"axis":"z","position":0,"reduce":"median"})", "reduce \"median\" is not"},
      {R"({"axis":"z","position":0,"reduce":1})", "\"reduce\" must be a string"},
      {R"([1,2])", "must be a JSON object"},
  };
  for (const auto& [text, want] : cases) {
    const auto a = parse_slice_request(nlohmann::json::parse(text));
    ASSERT_FALSE(a) << text;
    EXPECT_NE(a.error().find(want), std::string::npos) << text << " -> " << a.error();
  }
  // JSON text cannot say infinity, but a body built in code can.
  nlohmann::json body = {{"axis", "z"}, {"position", 0}};
  body["bounds"] = {0.0, 0.0, std::numeric_limits<double>::infinity(), 1.0};
  EXPECT_EQ(parse_slice_request(body).error(), "\"bounds\" must be finite numbers");
}

TEST(ApiPortFile, RoundTripsAndNamesWhatIsWrong) {
  EXPECT_EQ(format_port_file(4730), "4730\n");
  EXPECT_EQ(parse_port_file("4730\n").value(), 4730u);
  EXPECT_EQ(parse_port_file("65535").value(), 65535u);  // the newline is optional
  EXPECT_EQ(parse_port_file("").error(), "api.port is empty");
  EXPECT_EQ(parse_port_file("\n").error(), "api.port: \"\" is not a port");
  EXPECT_EQ(parse_port_file("47 30\n").error(), "api.port: \"47 30\" is not a port");
  EXPECT_EQ(parse_port_file("4730\n\n").error(), "api.port: \"4730\n\" is not a port");
  EXPECT_EQ(parse_port_file("-1").error(), "api.port: \"-1\" is not a port");
  EXPECT_EQ(parse_port_file("0\n").error(), "api.port: 0 is not in 1..65535");
  EXPECT_EQ(parse_port_file("65536\n").error(), "api.port: 65536 is not in 1..65535");
  EXPECT_EQ(parse_port_file("99999999999999999999").error(),
            "api.port: \"9999999999999999\" is not a port");
}
