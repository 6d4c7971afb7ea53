#include "cavemap/daemon/nmea_output_config.hpp"

#include <utility>

#include <fmt/format.h>
#include <boost/asio/ip/address.hpp>
#include <nlohmann/json.hpp>

#include "cavemap/drivers/serial_transport.hpp"
#include "cavemap/protocol/common/config_keys.hpp"

namespace cavemap::daemon {
namespace {

namespace ip = boost::asio::ip;

// "192.168.1.0/24", "10.0.0.7" (one host), "fd00::/8".
void parse_allow(protocol::ConfigNode& node, NmeaOutputConfig& c) {
  const nlohmann::json* list = node.raw("allow_from");
  if (list == nullptr) return;
  if (!list->is_array())
    node.fail("allow_from", "must be a list of networks, e.g. [\"192.168.1.0/24\"]");
  for (const nlohmann::json& item : *list) {
    if (!item.is_string()) node.fail("allow_from", "must be a list of strings");
    std::string text = item.get<std::string>();
    if (text.find('/') == std::string::npos) {
      boost::system::error_code ec;
      const auto a = ip::make_address(text, ec);
      if (ec) node.fail("allow_from", fmt::format("\"{}\" is not an address or a network", text));
      text += a.is_v4() ? "/32" : "/128";
    }
    boost::system::error_code ec4, ec6;
    const auto v4 = ip::make_network_v4(text, ec4);
    if (!ec4) {
      c.allow_v4.push_back(v4.canonical());
      continue;
    }
    const auto v6 = ip::make_network_v6(text, ec6);
    if (!ec6) {
      c.allow_v6.push_back(v6.canonical());
      continue;
    }
    node.fail("allow_from", fmt::format("\"{}\" is not an address or a network", text));
  }
}

void parse_sentences(protocol::ConfigNode& node, protocol::nmea::PositionSentences& s) {
  const nlohmann::json* list = node.raw("sentences");
  if (list == nullptr) return;
  if (!list->is_array() || list->empty()) {
    node.fail("sentences", "must be a non-empty list out of GGA, RMC, HDT, GST");
  }
  s.gga = s.rmc = s.hdt = s.gst = false;
  for (const nlohmann::json& item : *list) {
    const std::string name = item.is_string() ? item.get<std::string>() : item.dump();
    bool* flag = name == "GGA"   ? &s.gga
                 : name == "RMC" ? &s.rmc
                 : name == "HDT" ? &s.hdt
                 : name == "GST" ? &s.gst
                                 : nullptr;
    if (flag == nullptr) {
      node.fail("sentences", fmt::format("{} is not one of GGA, RMC, HDT, GST", name));
    }
    *flag = true;
  }
}

std::filesystem::path resolved(const std::string& path) {
  std::error_code ec;
  auto p = std::filesystem::weakly_canonical(path, ec);
  return ec ? std::filesystem::path(path).lexically_normal() : p;
}

using protocol::ConfigKeys;
using protocol::key;
using C = NmeaOutputConfig;

nlohmann::json allow_json(const C& c) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& n : c.allow_v4) out.push_back(n.to_string());
  for (const auto& n : c.allow_v6) out.push_back(n.to_string());
  return out;
}

nlohmann::json sentences_json(const C& c) {
  nlohmann::json out = nlohmann::json::array();
  const protocol::nmea::PositionSentences& s = c.sentences;
  for (const auto& [on, name] : {std::pair{s.gga, "GGA"}, std::pair{s.rmc, "RMC"},
                                 std::pair{s.hdt, "HDT"}, std::pair{s.gst, "GST"}}) {
    if (on) out.push_back(name);
  }
  return out;
}

const ConfigKeys<C>& nmea_keys() {
  static const ConfigKeys<C> keys = {
      key("enabled", &C::enabled),
      key("bind", &C::bind),
      key("port", &C::port, 0, 65535),
      protocol::custom<C>("allow_from", parse_allow, allow_json),
      key("max_clients", &C::max_clients, 1, 256),
      key("max_queue_bytes", &C::max_queue_bytes, 1024, 16 << 20),
      key("rate_hz", &C::rate_hz, 0.1, 10.0),
      protocol::custom<C>(
          "talker",
          [](protocol::ConfigNode& n, C& c) {
            c.sentences.talker = n.get_string("talker", c.sentences.talker);
          },
          [](const C& c) { return nlohmann::json(c.sentences.talker); }),
      protocol::custom<C>(
          "sentences", [](protocol::ConfigNode& n, C& c) { parse_sentences(n, c.sentences); },
          sentences_json),
      key("pty_link", &C::pty_link),
  };
  return keys;
}

// nmea.serial: a plotter on a cable.
const ConfigKeys<C>& serial_keys() {
  static const ConfigKeys<C> keys = {
      key("path", &C::serial_path),
      key("baud", &C::serial_baud, 0, 4'000'000),
  };
  return keys;
}

}  // namespace

bool address_allowed(const NmeaOutputConfig& config, const ip::address& address) {
  if (address.is_loopback()) return true;
  if (address.is_v6() && address.to_v6().is_v4_mapped()) {
    return address_allowed(config, ip::make_address_v4(ip::v4_mapped, address.to_v6()));
  }
  if (address.is_v4()) {
    const auto a = address.to_v4();
    for (const auto& n : config.allow_v4) {
      if (ip::make_network_v4(a, n.prefix_length()).canonical() == n) return true;
    }
    return false;
  }
  const auto a = address.to_v6();
  for (const auto& n : config.allow_v6) {
    if (ip::make_network_v6(a, n.prefix_length()).canonical() == n) return true;
  }
  return false;
}

std::optional<std::string> same_device_path(const std::string& path,
                                            const std::vector<std::string>& device_paths) {
  if (path.empty()) return std::nullopt;
  const auto mine = resolved(path);
  for (const std::string& d : device_paths) {
    if (d.empty()) continue;
    if (std::filesystem::path(d).lexically_normal() ==
            std::filesystem::path(path).lexically_normal() ||
        resolved(d) == mine) {
      return d;
    }
  }
  return std::nullopt;
}

NmeaOutputConfig parse_nmea_output(protocol::ConfigNode& node,
                                   const std::vector<drivers::DeviceConfig>& devices) {
  NmeaOutputConfig c;
  for (const drivers::DeviceConfig& d : devices) {
    if (d.link == drivers::DeviceConfig::Link::serial) c.device_paths.push_back(d.serial.path);
    if (d.link == drivers::DeviceConfig::Link::usb) c.device_usb.push_back(d.usb);
  }
  const auto refuse_device = [&](protocol::ConfigNode& n, std::string_view key,
                                 const std::string& path) {
    for (const drivers::DeviceConfig& d : devices) {
      if (d.link == drivers::DeviceConfig::Link::serial &&
          same_device_path(path, {d.serial.path})) {
        n.fail(key, fmt::format("{} is the line of devices.{}: an NMEA output must never be a "
                                "device (cavemap writes to no device but the sonar head)",
                                path, d.name));
      }
    }
  };
  read_keys(node, nmea_keys(), c);
  boost::system::error_code ec;
  const auto address = ip::make_address(c.bind, ec);
  if (ec) node.fail("bind", fmt::format("\"{}\" is not an IP address", c.bind));
  if (!address.is_loopback() && c.allow_v4.empty() && c.allow_v6.empty()) {
    node.fail("allow_from",
              fmt::format("required when nmea.bind ({}) is not a loopback address: the stream "
                          "takes no token, so list the networks that may read it",
                          c.bind));
  }
  if (!protocol::nmea::valid_talker(c.sentences.talker)) {
    node.fail("talker", fmt::format("\"{}\" is not two upper-case letters (IN, GP, GN, II)",
                                    c.sentences.talker));
  }
  {
    protocol::ConfigNode serial = node.child("serial");
    read_keys(serial, serial_keys(), c);
    if (!drivers::is_supported_baud(c.serial_baud)) {
      serial.fail("baud", fmt::format("{} is not a supported baud rate", c.serial_baud));
    }
    refuse_device(serial, "path", c.serial_path);
    serial.finish();
  }
  refuse_device(node, "pty_link", c.pty_link);
  if (!c.serial_path.empty() && !c.pty_link.empty() &&
      same_device_path(c.pty_link, {c.serial_path})) {
    node.fail("pty_link", "must not be the serial output's path");
  }
  node.finish();
  return c;
}

protocol::KeyDefaults nmea_output_defaults() {
  protocol::KeyDefaults out;
  add_defaults(out, "", nmea_keys());
  add_defaults(out, "serial.", serial_keys());
  return out;
}

}  // namespace cavemap::daemon
