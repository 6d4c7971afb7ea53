#pragma once
// The API's protocol version (newline-delimited JSON over TCP; see docs/api.md).
//
// Changelog (bump minor for additions a client may ignore, major for anything that breaks one):
//   1.0  VERSION greeting; requests "version", "status", "devices", "watch" (streams device,
//        ping, telemetry, position); ERROR objects.
//   1.1  The map: "map_info", "slice", "changes", "snapshot"; the "map" watch stream.

namespace cavemap::protocol::api {

inline constexpr int kProtoMajor = 1;
inline constexpr int kProtoMinor = 1;

}  // namespace cavemap::protocol::api
