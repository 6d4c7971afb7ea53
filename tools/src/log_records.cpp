#include "log_records.hpp"

#include <map>
#include <memory>
#include <set>

#include <fmt/format.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include "cavemap/daemon/config.hpp"
#include "cavemap/drivers/device_driver.hpp"
#include "cavemap/drivers/environment.hpp"
#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/acqlog/mcap_reader.hpp"
#include "cavemap/protocol/common/stream_decoder.hpp"

namespace cavemap::tools {
namespace {

namespace mcap = protocol::mcap;
namespace acqlog = protocol::acqlog;

class RunVisitor final : public mcap::McapVisitor {
 public:
  void on_channel(const mcap::Channel& c) override {
    if (c.topic == acqlog::kEventsTopic) events.insert(c.id);
    if (c.topic == acqlog::kAnchorTopic) anchors.insert(c.id);
  }
  void on_message(const mcap::MessageView& m, const mcap::Channel&,
                  const mcap::MessagePosition&) override {
    if (!run.anchor && anchors.count(m.channel_id) != 0) {
      const auto j = nlohmann::json::parse(m.data.begin(), m.data.end(), nullptr, false);
      if (j.is_object() && j.value("lat_deg", nlohmann::json()).is_number() &&
          j.value("lon_deg", nlohmann::json()).is_number() &&
          j.value("height_m", nlohmann::json()).is_number()) {
        run.anchor = mapping::GeoAnchor{j["lat_deg"].get<double>(), j["lon_deg"].get<double>(),
                                        j["height_m"].get<double>()};
      }
    } else if (!run.config && events.count(m.channel_id) != 0) {
      const auto j = nlohmann::json::parse(m.data.begin(), m.data.end(), nullptr, false);
      if (j.is_object() && j.value("type", "") == "config" && j.contains("config")) {
        run.config = j.at("config");
      }
    }
  }
  std::set<std::uint16_t> events, anchors;
  LogRun run;
};

// The session's services for a driver that only decodes: nothing is sent, no timer fires.
class OfflineContext final : public drivers::DriverContext {
 public:
  OfflineContext(const drivers::Environment& environment, const RecordFn& publish,
                 std::string device)
      : environment_(environment),
        publish_(publish),
        device_(std::move(device)),
        log_(std::make_shared<spdlog::logger>("offline-" + device_,
                                              std::make_shared<spdlog::sinks::null_sink_mt>())) {}
  bool send(protocol::ByteVector) override { return false; }
  void set_state(protocol::DeviceState, std::string_view) override {}
  void start_timer(int, std::chrono::milliseconds) override {}
  void cancel_timer(int) override {}
  std::error_code set_baud(unsigned) override { return {}; }
  void publish(protocol::Record record) override { publish_(device_, record); }
  void count(std::string_view, std::uint64_t) override {}
  [[nodiscard]] protocol::RxTime now() const override { return now_; }
  [[nodiscard]] spdlog::logger& log() override { return *log_; }
  [[nodiscard]] const drivers::Environment& environment() const override { return environment_; }
  void set_now(protocol::RxTime t) { now_ = t; }

 private:
  const drivers::Environment& environment_;
  const RecordFn& publish_;
  std::string device_;
  std::shared_ptr<spdlog::logger> log_;
  protocol::RxTime now_;
};

// One device as its DeviceSession decodes it: framer and decoder, then the driver's amendments.
class OfflineDevice final : public protocol::StreamSink {
 public:
  OfflineDevice(const drivers::DeviceConfig& config, const drivers::Environment& environment,
                const RecordFn& publish, LogRecordStats& stats)
      : driver_(config.make_driver()),
        decoder_(driver_->make_framer(), driver_->make_decoder()),
        context_(environment, publish, config.name),
        publish_(publish),
        name_(config.name),
        stats_(stats) {}
  void feed(protocol::Bytes bytes, protocol::RxTime time) {
    context_.set_now(time);
    decoder_.feed(bytes, time, *this);
  }
  void on_record(protocol::Record&& record) override {
    driver_->on_record(record, context_);
    ++stats_.records;
    publish_(name_, record);
  }
  void on_decode_error(const protocol::Frame&, const protocol::DecodeError&) override {
    ++stats_.decode_errors;
  }

 private:
  std::unique_ptr<drivers::DeviceDriver> driver_;
  protocol::StreamDecoder decoder_;
  OfflineContext context_;
  const RecordFn& publish_;
  std::string name_;
  LogRecordStats& stats_;
};

class DeviceBytesVisitor final : public mcap::McapVisitor {
 public:
  DeviceBytesVisitor(const std::vector<drivers::DeviceConfig>& devices, const RecordFn& f,
                     LogRecordStats& stats)
      : devices_(devices), stats_(stats) {
    // As the daemon keeps it: the boat GPS's magnetic variation, for the ROV compass.
    publish_ = [this, &f](std::string_view device, const protocol::Record& record) {
      if (device == "gps") {
        if (const auto* fix = std::get_if<protocol::GnssFix>(&record); fix && fix->magvar_deg) {
          environment_.magnetic_variation_deg = fix->magvar_deg;
          environment_.magnetic_variation_steady_ns = fix->time.steady_ns;
        }
      }
      f(device, record);
    };
  }
  void on_channel(const mcap::Channel& c) override {
    const auto info = acqlog::raw_channel_info(c);
    if (!info || info->direction != acqlog::RawDirection::rx) return;
    for (const drivers::DeviceConfig& d : devices_) {
      if (d.name != info->device) continue;
      auto& device = by_device_[d.name];
      if (!device) device = std::make_unique<OfflineDevice>(d, environment_, publish_, stats_);
      channels_[c.id] = device.get();
      return;
    }
    channels_[c.id] = nullptr;
  }
  void on_message(const mcap::MessageView& m, const mcap::Channel&,
                  const mcap::MessagePosition&) override {
    const auto it = channels_.find(m.channel_id);
    if (it == channels_.end()) return;
    if (it->second == nullptr) {
      ++stats_.unconfigured;
      return;
    }
    const protocol::RxTime t{static_cast<std::int64_t>(m.publish_time),
                             static_cast<std::int64_t>(m.log_time)};
    if (stats_.messages++ == 0) stats_.first_steady_ns = t.steady_ns;
    stats_.last_steady_ns = std::max(stats_.last_steady_ns, t.steady_ns);
    it->second->feed(m.data, t);
  }

 private:
  const std::vector<drivers::DeviceConfig>& devices_;
  LogRecordStats& stats_;
  drivers::Environment environment_;
  RecordFn publish_;
  std::map<std::string, std::unique_ptr<OfflineDevice>> by_device_;
  std::map<std::uint16_t, OfflineDevice*> channels_;
};

}  // namespace

tl::expected<LogRun, std::string> read_log_run(protocol::Bytes file) {
  RunVisitor v;
  auto scanned = mcap::scan(file, v);
  if (!scanned) return tl::unexpected(scanned.error().message);
  v.run.complete = scanned->complete;
  return v.run;
}

tl::expected<LogRecordStats, std::string> replay_log_records(protocol::Bytes file,
                                                             const nlohmann::json& config,
                                                             const RecordFn& f) {
  auto parsed = daemon::parse_config(config.dump());
  if (!parsed) return tl::unexpected(fmt::format("the config: {}", parsed.error()));
  LogRecordStats stats;
  DeviceBytesVisitor v(parsed->devices, f, stats);
  auto scanned = mcap::scan(file, v);
  if (!scanned) return tl::unexpected(scanned.error().message);
  return stats;
}

}  // namespace cavemap::tools
