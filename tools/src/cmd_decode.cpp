// cavemap decode --driver D FILE: decode a raw byte capture, one JSON object per line, with a
// summary line last (DESIGN.md "cavemap decode output"). Bytes that do not frame are skipped
// and counted, never fatal.

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/protocol/record_json.hpp"
#include "cavemap/protocol/wire_formats.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

struct DecodeOptions {
  std::string driver;
  std::string options = "{}";
  std::string file;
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

int run_decode(const DecodeOptions& o) {
  const protocol::WireFormat* format = protocol::find_wire_format(o.driver);
  if (format == nullptr) {
    throw CommandError(fmt::format("unknown driver \"{}\" (known: {})", o.driver, known_formats()));
  }
  const nlohmann::json options = nlohmann::json::parse(o.options, nullptr, false);
  if (options.is_discarded() || !options.is_object()) {
    throw CommandError("--options must be a JSON object");
  }
  std::unique_ptr<protocol::StreamDecoder> decoder;
  try {
    protocol::ConfigNode node(options, "options");
    decoder = format->make(node);
    node.finish();
  } catch (const protocol::ConfigError& e) {
    throw CommandError(e.what());
  }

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
  const protocol::StreamStats s = decoder->stats();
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
  return 0;
}

}  // namespace

void add_decode(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("decode", "decode a raw byte capture, one JSON object per line");
  auto o = std::make_shared<DecodeOptions>();
  cmd->add_option("--driver", o->driver, "wire format: " + known_formats())->required();
  cmd->add_option("--options", o->options,
                  "decoder options as a JSON object (the keys of the device's config section)");
  cmd->add_option("file", o->file, "raw bytes as they came off the wire ('-' reads stdin)")
      ->required();
  cmd->callback([&action, o] { action = [o] { return run_decode(*o); }; });
}

}  // namespace cavemap::tools
