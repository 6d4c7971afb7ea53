#pragma once
// The acquisition log's channel layout (docs/acquisition-log.md): which topics exist, what
// their messages hold, and the channel metadata that lets a reader (replay, decode, log info)
// find a device's bytes without knowing any device.
//
//   /<device>/rx           raw bytes as received, one message per read; no schema,
//                          encoding application/octet-stream
//   /<device>/tx           raw bytes the daemon sent to the device (e.g. sonar commands)
//   /<device>/<type>       decoded records as JSON (protocol::to_json), JSON schema
//                          "cavemap.<type>" (e.g. /sonar/head_data, /rov/telemetry, /gps/fix)
//   /map/rays              the rays the pose estimator handed the map worker, one message per
//                          ray (mapping/placed_ray_codec.hpp), so `cavemap map` can rebuild
//                          the live map exactly; encoding application/octet-stream, metadata
//                          cavemap.kind "derived" and "format" cavemap.placed_ray.1
//   /map/anchor            the local frame's geodetic origin, once known: a JSON object
//                          {"lat_deg", "lon_deg", "height_m"} (format cavemap.anchor.json)
//   /pose                  the ROV's state the pose estimator placed rays with, at most 5 a
//                          second of ping time: a JSON object (format cavemap.pose.json, keys
//                          in docs/acquisition-log.md), for tracks (`cavemap track`)
//   /cavemap/events        daemon events: device state changes, logging faults, the config
//                          at start, start/stop/rotation (JSON, schema "cavemap.event")
//
// Every message: log_time = CLOCK_REALTIME (UTC) ns when the bytes were read, publish_time =
// CLOCK_MONOTONIC ns of the same read, so both clocks are recoverable exactly (metadata key
// "publish_time" says so on every channel). Channels appear lazily, the first time a device,
// direction or record type is seen: no per-device code anywhere.

#include <optional>
#include <string>
#include <string_view>

#include "cavemap/protocol/acqlog/mcap_format.hpp"
#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::protocol::acqlog {

enum class RawDirection : std::uint8_t { rx, tx };
// As a raw channel's topic and "direction" metadata spell it (written and read back).
inline constexpr EnumNames<RawDirection, 2> kRawDirectionNames{{{
    {RawDirection::rx, "rx"},
    {RawDirection::tx, "tx"},
}}};

inline constexpr std::string_view kRawEncoding = "application/octet-stream";
inline constexpr std::string_view kJsonEncoding = "json";
inline constexpr std::string_view kJsonSchemaEncoding = "jsonschema";
inline constexpr std::string_view kEventsTopic = "/cavemap/events";
inline constexpr std::string_view kPlacedRaysTopic = "/map/rays";
inline constexpr std::string_view kPlacedRayFormat = "cavemap.placed_ray.1";
inline constexpr std::string_view kAnchorTopic = "/map/anchor";
inline constexpr std::string_view kAnchorFormat = "cavemap.anchor.json";
inline constexpr std::string_view kPoseTopic = "/pose";
inline constexpr std::string_view kPoseFormat = "cavemap.pose.json";
inline constexpr std::string_view kCorrectedPoseTopic = "/pose/corrected";
inline constexpr std::string_view kEventSchemaName = "cavemap.event";
// MCAP Metadata record written once per file: the daemon session and the file's place in it.
inline constexpr std::string_view kSessionMetadataName = "cavemap.session";

// Channel metadata keys.
inline constexpr std::string_view kMetaKind = "cavemap.kind";    // raw, record, events, derived
inline constexpr std::string_view kMetaFormat = "format";        // a derived channel's encoding
inline constexpr std::string_view kMetaDevice = "device";        // "sonar", "rov", ...
inline constexpr std::string_view kMetaDirection = "direction";  // "rx" or "tx"
inline constexpr std::string_view kMetaDriver = "driver";        // the driver configured, if known
inline constexpr std::string_view kMetaLink = "link";  // "serial /dev/cavemap/sonar 115200"
inline constexpr std::string_view kMetaRecordType = "record_type";  // "head_data", ...
inline constexpr std::string_view kMetaPublishTime = "publish_time";
inline constexpr std::string_view kPublishTimeIsMonotonic = "CLOCK_MONOTONIC ns of the read";

[[nodiscard]] std::string_view to_string(RawDirection d);
[[nodiscard]] std::string raw_topic(std::string_view device, RawDirection direction);
[[nodiscard]] std::string record_topic(std::string_view device, std::string_view record_type);

// What a raw channel's metadata says.
struct RawChannelInfo {
  std::string device;
  RawDirection direction = RawDirection::rx;
  std::string driver;  // may be empty (an imported or foreign log)
  std::string link;
};
[[nodiscard]] mcap::StringMap raw_channel_metadata(const RawChannelInfo& info);
// The raw-channel facts of a channel, or nullopt if it is not a raw byte channel. Channels
// from other writers count when their encoding is application/octet-stream and their topic is
// /<device>/rx or /<device>/tx.
[[nodiscard]] std::optional<RawChannelInfo> raw_channel_info(const mcap::Channel& channel);

[[nodiscard]] mcap::StringMap record_channel_metadata(std::string_view device,
                                                      std::string_view record_type);
[[nodiscard]] mcap::StringMap events_channel_metadata();
// A channel of data the daemon derived (not a device's bytes), in a cavemap binary format.
[[nodiscard]] mcap::StringMap derived_channel_metadata(std::string_view format);

// Bounds on names, so that a device name from a config file cannot make a topic of any size.
inline constexpr std::size_t kMaxDeviceNameBytes = 64;

}  // namespace cavemap::protocol::acqlog
