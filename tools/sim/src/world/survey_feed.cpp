#include "cavemap/sim/world/survey_feed.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/nmea/stream.hpp"
#include "cavemap/protocol/seanet/message.hpp"
#include "cavemap/protocol/videoray/pro3.hpp"
#include "cavemap/sim/gps_receiver.hpp"
#include "cavemap/sim/smart_tether.hpp"
#include "cavemap/sim/world/survey_devices.hpp"
#include "cavemap/sim/world/world_sonar.hpp"

namespace cavemap::sim::world {
namespace {

// Collects what a stream decoder yields.
class Collect final : public protocol::StreamSink {
 public:
  void on_record(protocol::Record&& r) override { records.push_back(std::move(r)); }
  std::vector<protocol::Record> records;
};

std::unique_ptr<protocol::StreamDecoder> nmea_decoder() {
  const nlohmann::json none = nlohmann::json::object();
  protocol::ConfigNode options(none, "options");
  return protocol::nmea::make_stream(options);
}

}  // namespace

tl::expected<std::unique_ptr<SurveyFeed>, std::string> SurveyFeed::create(
    const SurveyRunOptions& run, SurveyFeedOptions options) {
  auto world = make_world(run.world, run.seed);
  if (!world) return tl::unexpected(world.error());
  auto survey = make_survey(**world, run.survey, run.seed);
  if (!survey) return tl::unexpected(survey.error());
  if (!(options.pings_per_s > 0.0) || options.bins == 0 || !(options.bin_length_m > 0.0)) {
    return tl::unexpected(std::string("the feed's sonar needs bins, a bin length and a rate"));
  }
  return std::make_unique<SurveyFeed>(run, options, std::move(*world), std::move(*survey));
}

SurveyFeed::SurveyFeed(SurveyRunOptions run, SurveyFeedOptions options,
                       std::shared_ptr<const World> world, std::shared_ptr<const Survey> survey)
    : run_(std::move(run)),
      options_(options),
      world_(std::move(world)),
      survey_(std::move(survey)) {}

std::int64_t SurveyFeed::steady_ns(double t_s) const {
  return options_.steady_origin_ns + static_cast<std::int64_t>(std::llround(t_s * 1e9));
}

double SurveyFeed::survey_s(std::int64_t steady_ns) const {
  return static_cast<double>(steady_ns - options_.steady_origin_ns) * 1e-9;
}

double SurveyFeed::end_s() const {
  return std::min(options_.end_s, survey_->duration_s());
}

void SurveyFeed::play(
    const std::function<void(std::string_view, const protocol::Record&)>& f) const {
  const DeviceErrors errors = device_errors(run_);
  const BoatTrajectory boat = boat_trajectory(survey_, world_->anchor());

  GpsReceiverOptions go;
  go.drift_sigma_m = errors.gps_drift_sigma_m;
  go.drift_tau_s = kGpsTauS;
  go.seed = run_.seed * 2;
  GpsSentenceGenerator gps(go, boat);

  SmartTetherOptions to;
  to.mode = run_.tether == TetherMode::relative ? SmartTetherOptions::Mode::relative
                                                : SmartTetherOptions::Mode::absolute;
  to.base_error_m = errors.tether_base_m;
  to.error_per_metre = errors.tether_per_m;
  to.error_tau_s = kTetherTauS;
  to.seed = run_.seed * 2 + 1;
  TetherSentenceGenerator tether(to, boat, rov_trajectory(survey_));

  protocol::videoray::Pro3Options pro3;
  pro3.water_density = errors.water_density;

  EchoOptions echo;
  echo.noise_level = run_.echo_noise;
  echo.seed = run_.seed;
  const WorldSonarView view(world_, EchoModel(echo),
                            survey_head_pose(survey_, options_.steady_origin_ns, 1.0));

  auto gps_decoder = nmea_decoder();
  auto tether_decoder = nmea_decoder();
  const auto rx = [&](double t) {
    return protocol::RxTime{steady_ns(t),
                            options_.utc_origin_ns + static_cast<std::int64_t>(t * 1e9)};
  };
  const auto decode = [&](protocol::StreamDecoder& d, std::string_view device,
                          const std::string& text, double t) {
    Collect out;
    d.feed(protocol::Bytes(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), rx(t),
           out);
    for (const protocol::Record& r : out.records) f(device, r);
  };

  const double start = std::max(0.0, options_.start_s);
  const double end = end_s();
  // The next time of each source; the earliest goes first (ties in this order).
  double next[4] = {start, start, start, start};
  const double period[4] = {options_.gps_period_s, options_.tether_period_s, options_.rov_period_s,
                            1.0 / options_.pings_per_s};
  int bearing = protocol::seanet::kBearingAhead;
  std::uint64_t ping_index = 0;
  while (true) {
    int which = 0;
    for (int i = 1; i < 4; ++i)
      if (next[i] < next[which]) which = i;
    const double t = next[which];
    if (t >= end) break;
    next[which] = start + std::round((t - start) / period[which] + 1.0) * period[which];
    switch (which) {
      case 0: {
        gps.set_fix(survey_->gps_valid(t));
        std::string text;
        for (const std::string& s : gps.epoch(t)) text += s;
        decode(*gps_decoder, "gps", text, t);
        break;
      }
      case 1:
        decode(*tether_decoder, "tether", tether.sentence(t), t);
        break;
      case 2: {
        const SurveyState st = survey_->at(t);
        protocol::RovTelemetry tel;
        tel.time = rx(t);
        tel.source = "pro3";
        const int raw_heading = protocol::videoray::pro3::raw_heading_for(st.rov.heading_deg, pro3);
        const int raw_depth = protocol::videoray::pro3::raw_depth_for(st.depth_m, pro3);
        tel.raw_heading = raw_heading;
        tel.raw_depth = raw_depth;
        tel.heading_mag_deg = protocol::videoray::pro3::corrected_heading_deg(raw_heading, pro3);
        // The run's configured declination is 0: the driver's true heading is the compass's.
        tel.declination_deg = 0.0;
        tel.heading_true_deg = tel.heading_mag_deg;
        tel.depth_m = protocol::videoray::pro3::depth_m_from_raw(raw_depth, pro3);
        f("rov", protocol::Record(std::move(tel)));
        break;
      }
      case 3: {
        protocol::SonarPing ping;
        ping.time = rx(t);
        ping.bearing = static_cast<std::uint16_t>(bearing);
        ping.bin_length_m = options_.bin_length_m;
        ping.range_m = options_.bin_length_m * static_cast<double>(options_.bins);
        ping.step = static_cast<std::uint8_t>(options_.step_units);
        ping.mounting = survey_->at(t).mounting;
        ping.intensities.resize(options_.bins);
        view.render(ping.head_angle_rad(), ping.bearing, options_.bin_length_m, steady_ns(t),
                    ping_index++, ping.intensities);
        f("sonar", protocol::Record(std::move(ping)));
        bearing = (bearing + options_.step_units) % protocol::seanet::kBearingUnitsPerTurn;
        break;
      }
      default:
        break;
    }
  }
}

}  // namespace cavemap::sim::world
