#pragma once
// A fake /sys tree for USB discovery tests: devices with their idVendor/idProduct/serial files
// and the tty directories their kernel drivers would create (usb-serial: <intf>/ttyUSBn,
// cdc_acm: <intf>/tty/ttyACMn), as Linux lays them out under /sys/bus/usb/devices.

#include <filesystem>
#include <fstream>
#include <string>

namespace cavemap::test {

class FakeSysfs {
 public:
  explicit FakeSysfs(std::filesystem::path root) : root_(std::move(root)) {
    std::filesystem::create_directories(devices());
  }
  [[nodiscard]] const std::filesystem::path& root() const { return root_; }
  [[nodiscard]] std::filesystem::path devices() const { return root_ / "bus/usb/devices"; }

  // A USB device `sysname` ("1-1.2"); `tty` "" for one without a tty (a hub).
  void plug(const std::string& sysname, const std::string& vid, const std::string& pid,
            const std::string& serial, const std::string& tty) const {
    const auto dev = devices() / sysname;
    std::filesystem::create_directories(dev);
    std::ofstream(dev / "idVendor") << vid << "\n";
    std::ofstream(dev / "idProduct") << pid << "\n";
    if (!serial.empty()) std::ofstream(dev / "serial") << serial << "\n";
    const auto intf = devices() / (sysname + ":1.0");
    std::filesystem::create_directories(intf);
    if (tty.rfind("ttyACM", 0) == 0) {
      std::filesystem::create_directories(intf / "tty" / tty);
    } else if (!tty.empty()) {
      std::filesystem::create_directories(intf / tty / "tty" / tty);
    }
  }
  void unplug(const std::string& sysname) const {
    std::filesystem::remove_all(devices() / sysname);
    std::filesystem::remove_all(devices() / (sysname + ":1.0"));
  }

 private:
  std::filesystem::path root_;
};

}  // namespace cavemap::test
