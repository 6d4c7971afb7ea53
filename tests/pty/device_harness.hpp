#pragma once
// A device session built from a JSON device section exactly as cavemapd builds it
// (parse_device_config, then DeviceSession), with everything it publishes collected.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cavemap/drivers/device_config.hpp"
#include "cavemap/drivers/device_session.hpp"
#include "test_support.hpp"

namespace cavemap::test {

struct DeviceHarness {
  boost::asio::io_context io;
  drivers::Bus bus;
  drivers::NullRawSink raw;
  std::vector<protocol::Record> records;
  std::vector<protocol::DeviceState> states;
  std::unique_ptr<drivers::DeviceSession> session;
  drivers::DeviceConfig config;

  DeviceHarness() {
    bus.subscribe([this](std::string_view, const protocol::Record& r) {
      if (const auto* e = std::get_if<protocol::DeviceEvent>(&r)) {
        states.push_back(e->state);
      } else {
        records.push_back(r);
      }
    });
  }

  // `role` is the device name; `section` the JSON of devices.<role>.
  void start(const std::string& role, const nlohmann::json& section,
             std::string_view default_driver) {
    protocol::ConfigNode node(section, "devices." + role);
    config = drivers::parse_device_config(node, role, default_driver);
    start_config();
  }
  void start_config() {
    session = std::make_unique<drivers::DeviceSession>(
        io, config.name, config.describe_link(), config.transport_factory(), config.make_driver(),
        raw, bus, config.reopen);
    session->start();
  }

  template <class T>
  [[nodiscard]] std::vector<T> all() const {
    std::vector<T> out;
    for (const auto& r : records) {
      if (const auto* v = std::get_if<T>(&r)) out.push_back(*v);
    }
    return out;
  }
  template <class T>
  [[nodiscard]] std::size_t count() const {
    return all<T>().size();
  }
  bool wait(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
    return run_until(io, done, timeout);
  }
  bool wait_state(protocol::DeviceState s, std::chrono::milliseconds timeout) {
    return wait([&] { return session->state() == s; }, timeout);
  }
  [[nodiscard]] std::uint64_t counter(const std::string& name) const {
    const auto st = session->status();
    const auto it = st.driver_counters.find(name);
    return it == st.driver_counters.end() ? 0 : it->second;
  }
};

}  // namespace cavemap::test
