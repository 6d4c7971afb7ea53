#include "cavemap/drivers/driver_registry.hpp"

#include <array>

#include "cavemap/drivers/gps/gpsd_driver.hpp"
#include "cavemap/drivers/gps/nmea_gps_driver.hpp"
#include "cavemap/drivers/raw_driver.hpp"
#include "cavemap/drivers/rov/videoray.hpp"
#include "cavemap/drivers/sonar/seanet_driver.hpp"
#include "cavemap/drivers/tether/kcf_tether_driver.hpp"

namespace cavemap::drivers {
namespace {

const std::array kDrivers = {
    DriverEntry{"raw", "record the bytes only, decode nothing", 115200, "", &configure_raw_driver,
                &raw_driver_keys},
    DriverEntry{"nmea-gps", "NMEA 0183 GPS receiver (baud rate hunted)",
                gps::BaudHunter::kStandardBaud, "nmea", &gps::configure_nmea_gps,
                &gps::nmea_gps_driver_keys},
    DriverEntry{"gpsd", "gpsd's JSON socket as the GPS source (link tcp)", 4800, "gpsd-json",
                &gps::configure_gpsd, &gps::gpsd_driver_keys},
    DriverEntry{"kcf-tether", "KCF Smart Tether: KCF's GGA (absolute) or $PKCFR (relative)",
                gps::BaudHunter::kStandardBaud, "nmea", &tether::configure_kcf_tether,
                &tether::kcf_tether_driver_keys},
    // docs/protocols/seanet.md §12: 115200 8N1 on nearly every head.
    DriverEntry{"seanet", "Tritech SeaNet scanning sonar (Micron, Micron DST, SeaKing, MiniKing)",
                115200, "seanet", &sonar::configure_seanet_driver, &sonar::seanet_driver_keys},
    // VideoRay ROVs (docs/rov.md): 9600 baud RS-232 tap; 115200 baud RS-485.
    DriverEntry{"videoray-pro3", "VideoRay Pro III telemetry, passive (never transmits)", 9600,
                "videoray-pro3", &rov::configure_videoray_pro3, &rov::videoray_pro3_keys},
    DriverEntry{"videoray-pro4", "VideoRay Pro 4, read-only CSR polling or passive listening",
                115200, "videoray-pro4", &rov::configure_videoray_pro4, &rov::videoray_pro4_keys},
    DriverEntry{"videoray-cockpit", "VideoRay Cockpit's NMEA data export (never transmits)", 4800,
                "nmea", &rov::configure_videoray_cockpit, &rov::videoray_cockpit_keys},
};

}  // namespace

std::span<const DriverEntry> driver_entries() {
  return kDrivers;
}

const DriverEntry* find_driver(std::string_view name) {
  for (const DriverEntry& e : kDrivers) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

}  // namespace cavemap::drivers
