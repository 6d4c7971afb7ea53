#include "cavemap/protocol/videoray/pro4_decoder.hpp"

#include <cmath>

#include <fmt/format.h>

#include "cavemap/protocol/videoray/pro4.hpp"

namespace cavemap::protocol::videoray::pro4 {
namespace {

// Physical ranges, generous: a heading register may hold -180..180 (a VN100's yaw) or 0..360;
// anything beyond a full turn is a scaling mistake or a corrupted register.
constexpr double kMaxAbsHeading = 360.0;
constexpr double kMaxAbsPitch = 90.0;
constexpr double kMaxAbsRoll = 180.0;
constexpr double kMinWaterTemp = -5.0;  // sea water freezes near -2 °C
constexpr double kMaxWaterTemp = 50.0;
constexpr double kWaterTempCsrScale = 0.01;              // CSR 0x7A: °C × 100
constexpr double kWaterTempDeviceSpecificScale = 0.001;  // Response_Attitude_WaterTemp: m°C
constexpr std::uint8_t kDeviceSpecificTypeMask = 0x7F;

tl::unexpected<DecodeError> error(std::string message) {
  return tl::unexpected(DecodeError{"PRO4: " + std::move(message)});
}

double attitude_scale(const Pro4Options& o) {
  return o.attitude_scale == AngleScale::tenths ? 0.1 : 1.0;
}

// The raw attitude and pressure values, wherever they came from.
struct RawValues {
  std::optional<std::int16_t> heading, pitch, roll;
  std::optional<std::uint16_t> pressure_mbar;
  std::optional<double> water_temp_c;
};

tl::expected<RovTelemetry, DecodeError> to_telemetry(const RawValues& v, const Pro4Options& o,
                                                     RxTime time) {
  RovTelemetry t;
  t.time = time;
  t.source = "pro4";
  const double scale = attitude_scale(o);
  const char* scale_name = o.attitude_scale == AngleScale::tenths ? "deg10" : "deg";
  if (v.heading) {
    const double h = *v.heading * scale;
    if (std::fabs(h) > kMaxAbsHeading) {
      return error(
          fmt::format("heading register {} is {:.1f}° with heading_scale \"{}\": "
                      "beyond a full turn (check heading_scale)",
                      *v.heading, h, scale_name));
    }
    t.heading_mag_deg = wrap_360(h);
    t.raw_heading = *v.heading;
  }
  if (v.pitch) {
    const double p = *v.pitch * scale;
    if (std::fabs(p) > kMaxAbsPitch) {
      return error(
          fmt::format("pitch register {} is {:.1f}°, beyond ±{:.0f}°", *v.pitch, p, kMaxAbsPitch));
    }
    t.pitch_deg = p;
  }
  if (v.roll) {
    const double r = *v.roll * scale;
    if (std::fabs(r) > kMaxAbsRoll) {
      return error(
          fmt::format("roll register {} is {:.1f}°, beyond ±{:.0f}°", *v.roll, r, kMaxAbsRoll));
    }
    t.roll_deg = r;
  }
  if (v.pressure_mbar) {
    t.raw_depth = *v.pressure_mbar;
    t.depth_m = depth_from_gauge_mbar(*v.pressure_mbar - o.surface_pressure_mbar, o.water_density);
  }
  if (v.water_temp_c) {
    if (*v.water_temp_c < kMinWaterTemp || *v.water_temp_c > kMaxWaterTemp) {
      return error(fmt::format("water temperature {:.2f} °C is outside {:.0f}..{:.0f} °C",
                               *v.water_temp_c, kMinWaterTemp, kMaxWaterTemp));
    }
    t.water_temp_c = *v.water_temp_c;
  }
  if (t.heading_mag_deg && o.declination_deg) {
    t.declination_deg = o.declination_deg;
    t.heading_true_deg = true_from_magnetic(*t.heading_mag_deg, *o.declination_deg);
  }
  return t;
}

// The registers of interest that lie wholly inside a read of `data` from `address`.
RawValues from_csr_read(std::uint8_t address, Bytes data) {
  RawValues v;
  const auto reg16 = [&](std::uint8_t r) -> std::optional<std::uint16_t> {
    if (r < address || r + 2u > address + data.size()) return std::nullopt;
    return read_u16le(data, static_cast<std::size_t>(r - address));
  };
  v.pressure_mbar = reg16(reg::kPressure);
  if (auto h = reg16(reg::kHeading)) v.heading = static_cast<std::int16_t>(*h);
  if (auto p = reg16(reg::kPitch)) v.pitch = static_cast<std::int16_t>(*p);
  if (auto r = reg16(reg::kRoll)) v.roll = static_cast<std::int16_t>(*r);
  if (auto w = reg16(reg::kWaterTemp)) {
    v.water_temp_c = static_cast<std::int16_t>(*w) * kWaterTempCsrScale;
  }
  return v;
}

tl::expected<RawValues, DecodeError> from_device_specific(DeviceSpecific type, Bytes data) {
  const std::size_t need = type == DeviceSpecific::attitude_depth ? 8u : 10u;
  if (data.size() < need) {
    return error(fmt::format("device-specific reply type {} has {} data bytes, expected {}",
                             static_cast<int>(type), data.size(), need));
  }
  RawValues v;
  v.heading = read_i16le(data, 0);
  v.pitch = read_i16le(data, 2);
  v.roll = read_i16le(data, 4);
  v.pressure_mbar = read_u16le(data, 6);  // rov_sample.c: "depth is sent as mbar"
  if (type == DeviceSpecific::attitude_depth_water_temp) {
    v.water_temp_c = read_i16le(data, 8) * kWaterTempDeviceSpecificScale;
  }
  return v;
}

bool has_any(const RawValues& v) {
  return v.heading || v.pitch || v.roll || v.pressure_mbar || v.water_temp_c;
}

}  // namespace

Decoder::Decoder(Pro4Options options, CountHook hook) : options_(options), hook_(std::move(hook)) {}

void Decoder::count(std::uint64_t& counter, std::string_view name) {
  ++counter;
  if (hook_) hook_(name);
}

DecodeResult Decoder::decode(const Frame& frame, RecordSink& out) {
  auto packet = parse_packet(frame.bytes);
  if (!packet) return tl::unexpected(packet.error());
  const Header& h = packet->header;

  if (!h.response) {
    count(counters_.requests, "requests_seen");
    if (h.length > 0) count(counters_.writes_seen, "writes_seen");
    if (h.node == options_.node && h.flags != 0 && (h.flags & kFlagCsrRead) == 0) {
      last_device_specific_request_ = h.flags;
    }
    return {};
  }
  if (h.node != options_.node) {
    count(counters_.other_nodes, "other_nodes");
    return {};
  }
  if (packet->payload.empty()) return error("reply without a device type byte");
  const std::uint8_t device_type = packet->payload[0];
  if (device_type != kDeviceTypeRov) {
    count(counters_.other_devices, "other_devices");
    return {};
  }
  const Bytes data = packet->payload.subspan(1);

  RawValues values;
  if ((h.flags & kFlagCsrRead) != 0) {
    values = from_csr_read(h.address, data);
  } else {
    auto type = static_cast<std::uint8_t>(h.flags & kDeviceSpecificTypeMask);
    const auto known = [](std::uint8_t t) {
      return t >= static_cast<std::uint8_t>(DeviceSpecific::ack) &&
             t <= static_cast<std::uint8_t>(DeviceSpecific::full_csr);
    };
    const auto decodable = [](std::uint8_t t) {
      return t >= static_cast<std::uint8_t>(DeviceSpecific::attitude_depth) &&
             t <= static_cast<std::uint8_t>(DeviceSpecific::attitude_depth_health);
    };
    // FLAGS that name no known reply type (0, or beyond 5): the type asked for last.
    if (!known(type) && last_device_specific_request_) type = *last_device_specific_request_;
    if (decodable(type)) {
      auto v = from_device_specific(static_cast<DeviceSpecific>(type), data);
      if (!v) return tl::unexpected(v.error());
      values = *v;
    }
  }
  if (!has_any(values)) {
    count(counters_.without_telemetry, "replies_without_telemetry");
    return {};
  }
  auto telemetry = to_telemetry(values, options_, frame.time);
  if (!telemetry) return tl::unexpected(telemetry.error());
  ++counters_.replies;
  out.on_record(std::move(*telemetry));
  return {};
}

}  // namespace cavemap::protocol::videoray::pro4
