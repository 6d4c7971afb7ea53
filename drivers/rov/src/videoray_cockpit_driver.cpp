// videoray-cockpit: VideoRay Cockpit's "Data Export" (docs/protocols/videoray.md, "Cockpit Data
// Export"), the Pro 4's depth, heading, attitude and water temperature as NMEA-style sentences on a
// (virtual) COM port: $VRDPT, $VRHDG, $VRMTW and $PVRND. Read-only by construction: the driver
// never transmits.
//
// The NMEA framer and decoder are the GPS work's (protocol/nmea); this driver keeps only what
// Cockpit says about the ROV (RovTelemetry, source "cockpit") and completes the heading: a
// $VRHDG with its variation already gives the true heading, and the declination applied is
// recorded; otherwise the configured declination, else the boat GPS's magnetic variation.

#include <optional>

#include <fmt/format.h>

#include "cavemap/drivers/rov/videoray.hpp"
#include "cavemap/protocol/nmea/decoder.hpp"
#include "cavemap/protocol/nmea/framer.hpp"
#include "cavemap/protocol/videoray/count_hook.hpp"
#include "cavemap/protocol/videoray/units.hpp"
#include "passive_rov_driver.hpp"

namespace cavemap::drivers::rov {
namespace {

namespace vr = protocol::videoray;

struct CockpitOptions {
  std::optional<double> declination_deg;
  std::chrono::milliseconds silence{3000};
};

// The NMEA decoder, narrowed to Cockpit's telemetry.
class CockpitDecoder final : public protocol::FrameDecoder, private protocol::RecordSink {
 public:
  CockpitDecoder(std::optional<double> declination, vr::CountHook hook)
      : nmea_(protocol::nmea::make_decoder()), declination_(declination), hook_(std::move(hook)) {}

  protocol::DecodeResult decode(const protocol::Frame& frame, protocol::RecordSink& out) override {
    out_ = &out;
    auto r = nmea_->decode(frame, *this);
    out_ = nullptr;
    return r;
  }

 private:
  void on_record(protocol::Record&& record) override {
    auto* t = std::get_if<protocol::RovTelemetry>(&record);
    if (t == nullptr || t->source != "cockpit") {
      // Another talker's sentence on Cockpit's export port: not the ROV's.
      if (hook_) hook_("other_sentences");
      return;
    }
    if (t->heading_mag_deg && t->heading_true_deg && !t->declination_deg) {
      t->declination_deg = vr::angle_difference(*t->heading_mag_deg, *t->heading_true_deg);
    } else if (t->heading_mag_deg && !t->heading_true_deg && declination_) {
      t->declination_deg = declination_;
      t->heading_true_deg = vr::true_from_magnetic(*t->heading_mag_deg, *declination_);
    }
    out_->on_record(std::move(record));
  }

  std::unique_ptr<protocol::FrameDecoder> nmea_;
  std::optional<double> declination_;
  vr::CountHook hook_;
  protocol::RecordSink* out_ = nullptr;
};

class VideoRayCockpitDriver final : public PassiveRovDriver {
 public:
  explicit VideoRayCockpitDriver(CockpitOptions options)
      : PassiveRovDriver("Cockpit data export arriving (passive, never sends)", options.silence),
        declination_deg_(options.declination_deg) {}

  [[nodiscard]] std::string_view name() const override { return "videoray-cockpit"; }
  [[nodiscard]] std::unique_ptr<protocol::Framer> make_framer() override {
    return protocol::nmea::make_framer();
  }
  [[nodiscard]] std::unique_ptr<protocol::FrameDecoder> make_decoder() override {
    return std::make_unique<CockpitDecoder>(declination_deg_, count_hook());
  }

 private:
  std::optional<double> declination_deg_;
};

const protocol::ConfigKeys<CockpitOptions>& cockpit_keys() {
  static const protocol::ConfigKeys<CockpitOptions> keys = {
      protocol::key("declination_deg", &CockpitOptions::declination_deg, -180.0, 180.0),
      protocol::key("silence_ms", &CockpitOptions::silence, 100, 3'600'000),
  };
  return keys;
}

}  // namespace

DriverFactory configure_videoray_cockpit(protocol::ConfigNode& node) {
  CockpitOptions o;
  read_keys(node, cockpit_keys(), o);
  return [o] { return std::make_unique<VideoRayCockpitDriver>(o); };
}

protocol::KeyDefaults videoray_cockpit_keys() {
  protocol::KeyDefaults out;
  add_defaults(out, "", cockpit_keys());
  return out;
}

}  // namespace cavemap::drivers::rov
