#include <gtest/gtest.h>

#include "cavemap/protocol/api/port_file.hpp"
#include "cavemap/protocol/api/request.hpp"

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
