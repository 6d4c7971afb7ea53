#pragma once
// Every decoded record type, as one variant. Records carry their receive time; the device they
// came from travels beside them on the bus.

#include <variant>

#include "cavemap/protocol/records/device.hpp"
#include "cavemap/protocol/records/gnss.hpp"
#include "cavemap/protocol/records/rov.hpp"
#include "cavemap/protocol/records/sonar.hpp"

namespace cavemap::protocol {

using Record = std::variant<SonarAlive, SonarVersion, SonarBBUser, SonarAux, SonarOther, SonarPing,
                            RovTelemetry, GnssFix, GnssHeading, GnssSatellites, GnssDop,
                            GnssVelocity, GnssDateTime, GnssErrorStats, TetherOffset, DeviceEvent>;

[[nodiscard]] inline RxTime record_time(const Record& r) {
  return std::visit([](const auto& v) { return v.time; }, r);
}

}  // namespace cavemap::protocol
