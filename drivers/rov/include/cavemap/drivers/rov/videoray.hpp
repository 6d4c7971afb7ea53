#pragma once
// The VideoRay ROV drivers (docs/protocols/videoray.md; docs/rov.md). Safety first: none of them
// can move the vehicle.
//
// - videoray-pro3: listens to a tap of the Pro III's control-box link and never transmits
//   (the protocol has no read-only request).
// - videoray-pro4: polls depth, heading, pitch and roll (and, less often, water temperature)
//   with read-only CSR reads, or, in "listen" mode, only listens to another master's traffic.
//   Its may_send() admits exactly pro4::is_csr_read() frames for its node.
// - videoray-cockpit: listens to Cockpit's NMEA-style Data Export ($VRDPT, $VRHDG, $VRMTW,
//   $PVRND) through the NMEA framer and decoder; never transmits.
//
// Both publish RovTelemetry with the magnetic compass heading and, when a declination is known
// (configured, or the boat GPS's magnetic variation), the true heading.

#include "cavemap/drivers/device_config.hpp"

namespace cavemap::drivers::rov {

DriverFactory configure_videoray_pro3(protocol::ConfigNode& node);
DriverFactory configure_videoray_pro4(protocol::ConfigNode& node);
DriverFactory configure_videoray_cockpit(protocol::ConfigNode& node);

// Their keys and defaults (docs/config.md, drivers `videoray-*`).
[[nodiscard]] protocol::KeyDefaults videoray_pro3_keys();
[[nodiscard]] protocol::KeyDefaults videoray_pro4_keys();
[[nodiscard]] protocol::KeyDefaults videoray_cockpit_keys();

}  // namespace cavemap::drivers::rov
