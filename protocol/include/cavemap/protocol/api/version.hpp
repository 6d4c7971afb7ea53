#pragma once
// The API's protocol version (newline-delimited JSON over TCP; see docs/api.md).
//
// Changelog (bump minor for additions a client may ignore, major for anything that breaks one):
//   1.0  VERSION greeting; requests "version", "status", "devices", "watch" (streams device,
//        ping, telemetry, position), "pose"; STATUS component sections ("pose"); ERROR objects.
//   1.1  "fill" (wall filling into a fill-layer file in the state directory; FILL reply).
//   1.2  The map: "map_info", "slice", "changes", "snapshot"; the "map" watch stream.
//   1.3  STATUS section "viewer" (the live viewer's HTTP and WebSocket port, docs/viewer.md).

namespace cavemap::protocol::api {

inline constexpr int kProtoMajor = 1;
inline constexpr int kProtoMinor = 3;

}  // namespace cavemap::protocol::api
