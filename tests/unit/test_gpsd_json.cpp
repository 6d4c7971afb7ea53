// gpsd's JSON (docs/protocols/nmea-kcf.md, "gpsd JSON"): TPV into fixes, ATT into headings, the
// rest ignored, every malformed object a named error, and the line framer's bounds.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cavemap/protocol/nmea/gpsd_json.hpp"

using namespace cavemap;
using namespace cavemap::protocol;

namespace {

struct GpsdOut final : RecordSink {
  std::vector<Record> records;
  void on_record(Record&& r) override { records.push_back(std::move(r)); }
};

struct GpsdDecoded {
  std::vector<Record> records;
  std::string error;
};

GpsdDecoded decode_gpsd(std::string_view line, gpsd::DecoderOptions options = {}) {
  gpsd::JsonDecoder d(std::move(options));
  GpsdOut out;
  auto r = d.decode(Frame{as_bytes(line), {}}, out);
  return {std::move(out.records), r ? std::string() : r.error().message};
}

struct GpsdFrames final : FrameSink {
  std::vector<std::string> text;
  void on_frame(const Frame& f) override { text.emplace_back(as_chars(f.bytes)); }
};

}  // namespace

TEST(GpsdJson, TpvBecomesAFix) {
  const auto d = decode_gpsd(
      R"({"class":"TPV","device":"/dev/pts/1","mode":3,"time":"2014-12-31T03:07:19.000Z",)"
      R"("ept":0.005,"lat":-37.784788333,"lon":175.314896667,"altHAE":83.600,"altMSL":59.900,)"
      R"("alt":59.900,"track":181.3900,"magtrack":160.8900,"magvar":20.5,"speed":0.355,)"
      R"("climb":0.000,"eps":17.68,"geoidSep":23.700})"
      "\r\n");
  ASSERT_EQ(d.error, "");
  ASSERT_EQ(d.records.size(), 1u);
  const auto& f = std::get<GnssFix>(d.records[0]);
  EXPECT_EQ(f.sentence, "TPV");
  EXPECT_TRUE(f.valid);
  EXPECT_EQ(f.quality, 1);
  EXPECT_EQ(f.date, (UtcDate{2014, 12, 31}));
  EXPECT_EQ(f.utc->ms, ((3 * 60 + 7) * 60 + 19) * 1000);
  EXPECT_DOUBLE_EQ(*f.lat_deg, -37.784788333);
  EXPECT_DOUBLE_EQ(*f.lon_deg, 175.314896667);
  EXPECT_DOUBLE_EQ(*f.alt_msl_m, 59.9);
  EXPECT_DOUBLE_EQ(*f.geoid_sep_m, 23.7);
  EXPECT_DOUBLE_EQ(*f.speed_mps, 0.355);
  EXPECT_DOUBLE_EQ(*f.course_deg, 181.39);
  EXPECT_DOUBLE_EQ(*f.magvar_deg, 20.5);
}

TEST(GpsdJson, TpvWithoutFixAndOlderFields) {
  const auto none = decode_gpsd(R"({"class":"TPV","mode":1})");
  const auto& n = std::get<GnssFix>(none.records.at(0));
  EXPECT_FALSE(n.valid);
  EXPECT_EQ(n.quality, 0);
  EXPECT_FALSE(n.lat_deg);
  // gpsd before 3.20: "alt", and altHAE minus altMSL gives the separation.
  const auto old = decode_gpsd(R"({"class":"TPV","mode":3,"lat":1,"lon":2,"alt":10.0,"status":2})");
  const auto& o = std::get<GnssFix>(old.records.at(0));
  EXPECT_DOUBLE_EQ(*o.alt_msl_m, 10.0);
  EXPECT_EQ(o.quality, 2);  // DGPS
  const auto hae = decode_gpsd(R"({"class":"TPV","mode":3,"altMSL":10.0,"altHAE":33.5})");
  EXPECT_DOUBLE_EQ(*std::get<GnssFix>(hae.records.at(0)).geoid_sep_m, 23.5);
}

TEST(GpsdJson, AttHeadingAndIgnoredClasses) {
  const auto att = decode_gpsd(R"({"class":"ATT","device":"/dev/pts/1","heading":274.07})");
  EXPECT_DOUBLE_EQ(std::get<GnssHeading>(att.records.at(0)).true_deg, 274.07);
  EXPECT_TRUE(decode_gpsd(R"({"class":"ATT","pitch":1.0})").records.empty());
  for (const char* line :
       {R"({"class":"VERSION","release":"3.22","rev":"3.22","proto_major":3,"proto_minor":14})",
        R"({"class":"DEVICES","devices":[{"class":"DEVICE","path":"/dev/pts/1"}]})",
        R"({"class":"WATCH","enable":true,"json":true})", R"({"class":"SKY","hdop":1.1})",
        R"({"class":"FUTURE"})"}) {
    const auto d = decode_gpsd(line);
    EXPECT_EQ(d.error, "") << line;
    EXPECT_TRUE(d.records.empty()) << line;
  }
}

TEST(GpsdJson, DeviceFilter) {
  const gpsd::DecoderOptions only_acm{"/dev/ttyACM0"};
  EXPECT_TRUE(
      decode_gpsd(R"({"class":"TPV","device":"/dev/pts/1","mode":3})", only_acm).records.empty());
  EXPECT_TRUE(decode_gpsd(R"({"class":"TPV","mode":3})", only_acm).records.empty());
  EXPECT_EQ(
      decode_gpsd(R"({"class":"TPV","device":"/dev/ttyACM0","mode":3})", only_acm).records.size(),
      1u);
}

TEST(GpsdJson, EveryErrorIsNamed) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"class":"TPV")", "gpsd: not valid JSON"},
      {R"([1,2])", "gpsd: not a JSON object"},
      {R"({"mode":3})", "gpsd: object without a \"class\" string"},
      {R"({"class":3})", "gpsd: object without a \"class\" string"},
      {R"({"class":"TPV"})", "gpsd TPV: no \"mode\" (gpsd always sends it)"},
      {R"({"class":"TPV","mode":7})", "gpsd TPV.mode: 7 is out of range (0..3)"},
      {R"({"class":"TPV","mode":3,"lat":"x"})", "gpsd TPV.lat: \"x\" is not a number"},
      {R"({"class":"TPV","mode":3,"lat":91.0})", "gpsd TPV.lat: 91 is out of range (-90..90)"},
      {R"({"class":"TPV","mode":3,"time":5})", "gpsd TPV.time: 5 is not a string"},
      {R"({"class":"TPV","mode":3,"time":"yesterday"})",
       "gpsd TPV.time: \"yesterday\" is not yyyy-mm-ddThh:mm:ss[.s]Z"},
      {R"({"class":"TPV","mode":3,"time":"2014-13-31T03:07:19Z"})",
       "gpsd TPV.time: \"2014-13-31T03:07:19Z\" is not a date and time"},
      {R"({"class":"TPV","mode":3,"time":"2014-12-31T03:07:19.x0Z"})",
       "gpsd TPV.time: \"2014-12-31T03:07:19.x0Z\" has a bad fraction"},
      {R"({"class":"TPV","mode":3,"time":"2014-12-31T03:07:19+1Z"})",
       "gpsd TPV.time: \"2014-12-31T03:07:19+1Z\" is not yyyy-mm-ddThh:mm:ss[.s]Z"},
      {R"({"class":"ATT","heading":400})", "gpsd ATT.heading: 400 is out of range (0..360)"},
      {R"({"class":"ERROR","message":"Unrecognized request '?FOO'"})",
       "gpsd ERROR: Unrecognized request '?FOO'"},
  };
  for (const auto& [line, message] : cases) {
    const auto d = decode_gpsd(line);
    EXPECT_EQ(d.error, message) << line;
    EXPECT_TRUE(d.records.empty()) << line;
  }
}

TEST(GpsdJson, LineFramerSplitsBoundsAndRejects) {
  const std::string a = "{\"class\":\"VERSION\"}\r\n";
  const std::string b = "{\"class\":\"TPV\",\"mode\":1}\n";
  const std::string input =
      a + "\n" + "garbage\n" + b + std::string(gpsd::kMaxLine + 5, '{') + "\n" + a;
  for (std::size_t cut = 0; cut <= input.size(); cut += 97) {
    gpsd::LineFramer f;
    GpsdFrames out;
    f.feed(as_bytes(std::string_view(input).substr(0, cut)), {}, out);
    f.feed(as_bytes(std::string_view(input).substr(cut)), {}, out);
    f.finish();
    EXPECT_EQ(out.text, (std::vector<std::string>{a, b, a})) << cut;
    EXPECT_EQ(f.stats().bad_frames, 2u);
    EXPECT_EQ(f.stats().overruns, 1u);
    EXPECT_EQ(f.stats().skipped_bytes, 1 + 8 + gpsd::kMaxLine + 6);
  }
}
