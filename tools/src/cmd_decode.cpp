// cavemap decode --format F FILE: decode a raw byte capture, one JSON object per line, with a
// summary line last (docs/architecture.md, "The `cavemap` command-line contract"). Bytes that do
// not frame are skipped and counted, never fatal.
//
// FILE may also be an acquisition log (MCAP): then one device's received bytes (--device,
// needed when the log holds several) are decoded, read by read with their receive times, and
// --format defaults to the driver the log says produced them (--driver is its older name).

#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/drivers/driver_registry.hpp"
#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/acqlog/mcap_reader.hpp"
#include "cavemap/protocol/record_json.hpp"
#include "cavemap/protocol/wire_formats.hpp"
#include "mapped_file.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

struct DecodeOptions {
  std::string driver;
  std::string options = "{}";
  std::string file;
  std::string device;
};

// The received bytes of one device channel of a log, in file order.
class DeviceBytes final : public protocol::mcap::McapVisitor {
 public:
  void on_channel(const protocol::mcap::Channel& c) override {
    const auto info = protocol::acqlog::raw_channel_info(c);
    if (info && info->direction == protocol::acqlog::RawDirection::rx) channels[c.id] = *info;
  }
  void on_message(const protocol::mcap::MessageView& m, const protocol::mcap::Channel&,
                  const protocol::mcap::MessagePosition&) override {
    if (m.channel_id == wanted) messages.push_back(m);
  }
  std::map<std::uint16_t, protocol::acqlog::RawChannelInfo> channels;
  std::uint16_t wanted = 0;
  std::vector<protocol::mcap::MessageView> messages;
};

class PrintingSink final : public protocol::StreamSink {
 public:
  void on_record(protocol::Record&& record) override {
    const std::string line =
        protocol::to_json(record).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    std::fwrite(line.data(), 1, line.size(), stdout);
    std::fputc('\n', stdout);
  }
  void on_decode_error(const protocol::Frame&, const protocol::DecodeError& e) override {
    const nlohmann::json j = {{"type", "error"}, {"message", e.message}};
    std::printf("%s\n", j.dump().c_str());
  }
};

std::string known_formats() {
  std::string s;
  for (const auto& f : protocol::wire_formats()) s += (s.empty() ? "" : ", ") + std::string(f.name);
  return s.empty() ? "none yet" : s;
}

// A wire format by its own name, or by a device driver's (the name a log records: the daemon's
// "nmea-gps" decodes as "nmea").
const protocol::WireFormat* find_format(const std::string& name) {
  if (const protocol::WireFormat* f = protocol::find_wire_format(name)) return f;
  const drivers::DriverEntry* d = drivers::find_driver(name);
  if (d == nullptr) return nullptr;
  if (d->wire_format.empty()) {
    throw CommandError(
        fmt::format("driver \"{}\" decodes nothing (it records the bytes only); "
                    "give --format with a wire format (known: {})",
                    name, known_formats()));
  }
  return protocol::find_wire_format(d->wire_format);
}

std::unique_ptr<protocol::StreamDecoder> make_decoder(const DecodeOptions& o,
                                                      const std::string& driver) {
  const protocol::WireFormat* format = find_format(driver);
  if (format == nullptr) {
    throw CommandError(fmt::format("unknown driver \"{}\" (known: {})", driver, known_formats()));
  }
  const nlohmann::json options = nlohmann::json::parse(o.options, nullptr, false);
  if (options.is_discarded() || !options.is_object()) {
    throw CommandError("--options must be a JSON object");
  }
  try {
    protocol::ConfigNode node(options, "options");
    auto decoder = format->make(node);
    node.finish();
    return decoder;
  } catch (const protocol::ConfigError& e) {
    throw CommandError(e.what());
  }
}

void print_summary(const protocol::StreamStats& s, std::uint64_t bytes) {
  const nlohmann::json summary = {{"type", "summary"},
                                  {"frames", s.framer.frames},
                                  {"errors", s.framer.bad_frames + s.decode_errors},
                                  {"skipped_bytes", s.framer.skipped_bytes},
                                  {"bad_frames", s.framer.bad_frames},
                                  {"decode_errors", s.decode_errors},
                                  {"overruns", s.framer.overruns},
                                  {"records", s.records},
                                  {"bytes", bytes}};
  std::printf("%s\n", summary.dump().c_str());
}

int run_decode_log(const DecodeOptions& o) {
  auto file = MappedFile::open(o.file);
  if (!file) throw CommandError(file.error());
  // First pass: which device channels exist (they are all defined before their messages).
  DeviceBytes pick;
  auto scanned = protocol::mcap::scan(file->bytes(), pick);
  if (!scanned) throw CommandError(fmt::format("{}: {}", o.file, scanned.error().message));
  std::string devices;
  for (const auto& [id, info] : pick.channels) {
    devices += (devices.empty() ? "" : ", ") + info.device;
    if (info.device == o.device || (o.device.empty() && pick.channels.size() == 1)) {
      pick.wanted = id;
    }
  }
  if (pick.channels.empty()) throw CommandError(fmt::format("{}: no device byte channels", o.file));
  if (pick.wanted == 0) {
    throw CommandError(fmt::format(
        "{}: {} (devices in this log: {})", o.file,
        o.device.empty() ? "--device is needed" : "no device \"" + o.device + "\"", devices));
  }
  const auto& info = pick.channels.at(pick.wanted);
  const std::string driver = o.driver.empty() ? info.driver : o.driver;
  if (driver.empty()) {
    throw CommandError(fmt::format("{}: the log does not say which driver {} used; give --format",
                                   o.file, info.device));
  }
  auto decoder = make_decoder(o, driver);
  auto again = protocol::mcap::scan(file->bytes(), pick);
  if (!again->complete) {
    std::fprintf(stderr, "cavemap decode: %s is unfinished; decoding what it holds\n",
                 o.file.c_str());
  }
  PrintingSink sink;
  std::uint64_t bytes = 0;
  for (const auto& m : pick.messages) {
    bytes += m.data.size();
    // publish_time is the monotonic receive time (docs/acquisition-log.md).
    decoder->feed(m.data,
                  protocol::RxTime{static_cast<std::int64_t>(m.publish_time),
                                   static_cast<std::int64_t>(m.log_time)},
                  sink);
  }
  decoder->finish();
  print_summary(decoder->stats(), bytes);
  return 0;
}

int run_decode(const DecodeOptions& o) {
  if (o.file != "-" && looks_like_mcap(o.file)) return run_decode_log(o);
  if (o.driver.empty()) throw CommandError("--format is required for a raw byte capture");
  if (!o.device.empty()) throw CommandError("--device applies only to acquisition logs");
  auto decoder = make_decoder(o, o.driver);

  std::ifstream file;
  std::istream* in = &std::cin;
  if (o.file != "-") {
    file.open(o.file, std::ios::binary);
    if (!file) throw CommandError(fmt::format("{}: cannot open", o.file));
    in = &file;
  }
  PrintingSink sink;
  std::vector<char> buffer(64 * 1024);
  std::uint64_t bytes = 0;
  while (*in) {
    in->read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const auto n = static_cast<std::size_t>(in->gcount());
    if (n == 0) break;
    bytes += n;
    decoder->feed(protocol::Bytes(reinterpret_cast<const std::uint8_t*>(buffer.data()), n), {},
                  sink);
  }
  if (in->bad()) throw CommandError(fmt::format("{}: read error", o.file));
  decoder->finish();
  print_summary(decoder->stats(), bytes);
  return 0;
}

}  // namespace

void add_decode(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("decode", "decode a raw byte capture, one JSON object per line");
  auto o = std::make_shared<DecodeOptions>();
  cmd->add_option("--format,--driver", o->driver,
                  "wire format: " + known_formats() +
                      " (for a log: default, the driver that recorded the device)");
  cmd->add_option("--device", o->device,
                  "for an acquisition log (.mcap): the device whose bytes to decode");
  cmd->add_option("--options", o->options,
                  "decoder options as a JSON object (the keys of the device's config section)");
  cmd->add_option("file", o->file,
                  "raw bytes as they came off the wire ('-' reads stdin), or an acquisition log")
      ->required();
  cmd->callback([&action, o] { action = [o] { return run_decode(*o); }; });
}

}  // namespace cavemap::tools
