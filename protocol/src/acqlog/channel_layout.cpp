#include "cavemap/protocol/acqlog/channel_layout.hpp"

namespace cavemap::protocol::acqlog {

std::string_view to_string(RawDirection d) {
  return kRawDirectionNames.name(d);
}

std::string raw_topic(std::string_view device, RawDirection direction) {
  return "/" + std::string(device) + "/" + std::string(to_string(direction));
}

std::string record_topic(std::string_view device, std::string_view record_type) {
  return "/" + std::string(device) + "/" + std::string(record_type);
}

mcap::StringMap raw_channel_metadata(const RawChannelInfo& info) {
  mcap::StringMap m = {{std::string(kMetaKind), "raw"},
                       {std::string(kMetaDevice), info.device},
                       {std::string(kMetaDirection), std::string(to_string(info.direction))},
                       {std::string(kMetaPublishTime), std::string(kPublishTimeIsMonotonic)}};
  if (!info.driver.empty()) m[std::string(kMetaDriver)] = info.driver;
  if (!info.link.empty()) m[std::string(kMetaLink)] = info.link;
  return m;
}

std::optional<RawChannelInfo> raw_channel_info(const mcap::Channel& channel) {
  if (channel.message_encoding != kRawEncoding) return std::nullopt;
  auto get = [&](std::string_view key) -> std::string {
    const auto it = channel.metadata.find(std::string(key));
    return it == channel.metadata.end() ? std::string() : it->second;
  };
  if (const std::string kind = get(kMetaKind); !kind.empty() && kind != "raw") return std::nullopt;
  RawChannelInfo info;
  std::string direction = get(kMetaDirection);
  info.device = get(kMetaDevice);
  if (info.device.empty() || direction.empty()) {
    // A log from another writer: "/<device>/rx" is enough.
    const std::string& t = channel.topic;
    const std::size_t slash = t.rfind('/');
    if (t.size() < 2 || t[0] != '/' || slash == 0 || slash == std::string::npos) {
      return std::nullopt;
    }
    if (info.device.empty()) info.device = t.substr(1, slash - 1);
    if (direction.empty()) direction = t.substr(slash + 1);
  }
  const std::optional<RawDirection> parsed = kRawDirectionNames.value(direction);
  if (!parsed) return std::nullopt;
  info.direction = *parsed;
  info.driver = get(kMetaDriver);
  info.link = get(kMetaLink);
  return info;
}

mcap::StringMap record_channel_metadata(std::string_view device, std::string_view record_type) {
  return {{std::string(kMetaKind), "record"},
          {std::string(kMetaDevice), std::string(device)},
          {std::string(kMetaRecordType), std::string(record_type)},
          {std::string(kMetaPublishTime), std::string(kPublishTimeIsMonotonic)}};
}

mcap::StringMap derived_channel_metadata(std::string_view format) {
  return {{std::string(kMetaKind), "derived"},
          {std::string(kMetaFormat), std::string(format)},
          {std::string(kMetaPublishTime), std::string(kPublishTimeIsMonotonic)}};
}

mcap::StringMap events_channel_metadata() {
  return {{std::string(kMetaKind), "events"},
          {std::string(kMetaPublishTime), std::string(kPublishTimeIsMonotonic)}};
}

}  // namespace cavemap::protocol::acqlog
