#pragma once
// An acquisition log's device records, decoded again from the bytes the devices sent (the
// /<device>/rx channels), with the drivers the log's own config named and configured: what the
// live daemon's bus carried, in the log's order, for re-running the pose estimator offline
// (`cavemap map --localise`, docs/localisation.md). A driver's behaviour on the wire (its
// handshake, its polling) is not replayed: nothing is ever sent, and a driver only amends the
// records it decodes (the sonar's mounting, the compass's declination), as it did live.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>
#include <tl/expected.hpp>

#include "cavemap/mapping/map_params.hpp"
#include "cavemap/protocol/common/bytes.hpp"
#include "cavemap/protocol/records.hpp"

namespace cavemap::tools {

// What a log says about its run, before its records: the config the daemon started with (its
// config event) and the local frame's origin (/map/anchor), when the log holds them.
struct LogRun {
  std::optional<nlohmann::json> config;
  std::optional<mapping::GeoAnchor> anchor;
  bool complete = true;  // false: an unfinished file (read as far as it goes)
};
[[nodiscard]] tl::expected<LogRun, std::string> read_log_run(protocol::Bytes file);

struct LogRecordStats {
  std::uint64_t messages = 0;       // received-byte messages of configured devices
  std::uint64_t records = 0;        // records decoded from them
  std::uint64_t decode_errors = 0;  // frames the decoders refused
  std::uint64_t unconfigured = 0;   // messages of a device the config does not name
  std::int64_t first_steady_ns = 0, last_steady_ns = 0;  // the receive times covered
};

using RecordFn = std::function<void(std::string_view device, const protocol::Record&)>;

// Decodes every device's received bytes with its driver from `config` (a whole cavemapd.json,
// as parse_config reads it) and calls f for each record, in file order. An error names a config
// that does not parse or a log that is not one.
[[nodiscard]] tl::expected<LogRecordStats, std::string> replay_log_records(
    protocol::Bytes file, const nlohmann::json& config, const RecordFn& f);

}  // namespace cavemap::tools
