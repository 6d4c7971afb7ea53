// cavemap map FILE -o MAP: build a map offline, with the daemon's pipeline (the `map` section of
// cavemapd.json, a RaySource, the beam model), as fast as the machine allows.
//
// Input today: a raw capture of the sonar's bytes, decoded with a registered wire format
// (--driver, as `cavemap decode`), every ping placed with map.fixed_pose and the --mounting
// given. Acquisition logs (issue 6) and the pose estimator (issue 7) slot in here as they land.

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/mapping/map_builder.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/protocol/wire_formats.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

struct MapOptions {
  std::string input;
  std::string output;
  std::string driver;
  std::string options = "{}";
  std::string config;
  std::string mounting = "horizontal";
  bool force = false;
};

// An acquisition log begins with the MCAP magic (reference/mcap.md).
constexpr std::array<std::uint8_t, 8> kMcapMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

mapping::MapConfig map_config(const MapOptions& o) {
  if (o.config.empty()) return {};
  std::ifstream in(o.config);
  if (!in) throw CommandError(fmt::format("{}: cannot open", o.config));
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false, /*ignore_comments=*/true);
  if (j.is_discarded() || !j.is_object()) {
    throw CommandError(fmt::format("{}: not valid JSON", o.config));
  }
  try {
    protocol::ConfigNode root(j, "");
    protocol::ConfigNode node = root.child("map");
    return mapping::parse_map_config(node);
  } catch (const protocol::ConfigError& e) {
    throw CommandError(fmt::format("{}: {}", o.config, e.what()));
  }
}

protocol::SonarOrientation orientation(const std::string& name) {
  if (name == "horizontal") return protocol::SonarOrientation::horizontal;
  if (name == "vertical_athwartships") return protocol::SonarOrientation::vertical_athwartships;
  if (name == "vertical_fore_aft") return protocol::SonarOrientation::vertical_fore_aft;
  throw CommandError(fmt::format(
      "--mounting \"{}\" is not horizontal, vertical_athwartships or vertical_fore_aft", name));
}

// Feeds decoded records to the builder, with the configured mounting stamped on every ping (a
// raw capture has no driver to do it).
class BuildingSink final : public protocol::StreamSink {
 public:
  BuildingSink(mapping::MapBuilder& builder, protocol::SonarOrientation orientation)
      : builder_(builder), orientation_(orientation) {}
  void on_record(protocol::Record&& record) override {
    if (auto* ping = std::get_if<protocol::SonarPing>(&record)) {
      ping->mounting.orientation = orientation_;
    }
    builder_.on_record("sonar", record);
  }

 private:
  mapping::MapBuilder& builder_;
  protocol::SonarOrientation orientation_;
};

int run_map(const MapOptions& o) {
  if (std::filesystem::exists(o.output) && !o.force) {
    throw CommandError(fmt::format("{} exists (--force replaces it)", o.output));
  }
  std::ifstream in(o.input, std::ios::binary);
  if (!in) throw CommandError(fmt::format("{}: cannot open", o.input));
  std::array<std::uint8_t, 8> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  if (in.gcount() == 8 && head == kMcapMagic) {
    throw CommandError(fmt::format(
        "{} is an acquisition log; this build cannot read logs yet (issue 6): give a raw sonar "
        "capture with --driver",
        o.input));
  }
  in.clear();
  in.seekg(0);
  if (o.driver.empty()) {
    throw CommandError("a raw capture needs --driver (the wire format of its bytes)");
  }
  const protocol::WireFormat* format = protocol::find_wire_format(o.driver);
  if (format == nullptr) {
    std::string known;
    for (const auto& f : protocol::wire_formats()) known += (known.empty() ? "" : ", ") + std::string(f.name);
    throw CommandError(fmt::format("unknown driver \"{}\" (known: {})", o.driver,
                                   known.empty() ? "none yet" : known));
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

  const mapping::MapConfig config = map_config(o);
  mapping::MapBuilder builder(config);
  BuildingSink sink(builder, orientation(o.mounting));
  const auto total = std::filesystem::file_size(o.input);
  const bool progress = ::isatty(STDERR_FILENO) == 1;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_report = t0;
  std::vector<char> buffer(1 << 20);
  std::uint64_t done = 0;
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const auto n = static_cast<std::size_t>(in.gcount());
    if (n == 0) break;
    decoder->feed(protocol::Bytes(reinterpret_cast<const std::uint8_t*>(buffer.data()), n), {},
                  sink);
    done += n;
    const auto now = std::chrono::steady_clock::now();
    if (progress && now - t0 > std::chrono::seconds(1) &&
        now - last_report > std::chrono::milliseconds(250)) {
      std::fprintf(stderr, "\r  %5.1f %%  %llu rays", 100.0 * static_cast<double>(done) / static_cast<double>(std::max<std::uintmax_t>(total, 1)),
                   static_cast<unsigned long long>(builder.stats().rays));
      last_report = now;
    }
  }
  if (in.bad()) throw CommandError(fmt::format("{}: read error", o.input));
  decoder->finish();
  if (progress && last_report != t0) std::fputc('\n', stderr);
  mapping::OctreeMap& map = builder.finish();
  auto saved = mapping::save_map(map.snapshot(), o.output);
  if (!saved) throw CommandError(saved.error());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const mapping::MapStats st = map.stats(true);
  const protocol::StreamStats ds = decoder->stats();
  std::printf(
      "%s: %llu rays (%llu not placeable, %llu refused), %llu cell updates, %llu known cells in "
      "%llu bricks, %.1f s; %llu frames, %llu bytes skipped\n",
      o.output.c_str(), static_cast<unsigned long long>(builder.stats().rays),
      static_cast<unsigned long long>(builder.rays_rejected()),
      static_cast<unsigned long long>(builder.stats().rays_refused),
      static_cast<unsigned long long>(builder.stats().cell_updates),
      static_cast<unsigned long long>(st.known_cells), static_cast<unsigned long long>(st.bricks),
      seconds, static_cast<unsigned long long>(ds.framer.frames),
      static_cast<unsigned long long>(ds.framer.skipped_bytes));
  return 0;
}

}  // namespace

void add_map(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "map", "build a map offline from a recording, with the daemon's map pipeline");
  auto o = std::make_shared<MapOptions>();
  cmd->add_option("input", o->input, "a raw sonar capture (acquisition logs: not yet)")
      ->required();
  cmd->add_option("-o,--output", o->output, "the map file to write (.cvm)")->required();
  cmd->add_option("--driver", o->driver, "the capture's wire format (as cavemap decode)");
  cmd->add_option("--options", o->options, "decoder options as a JSON object");
  cmd->add_option("--config", o->config,
                  "take the map settings (the \"map\" section) from this cavemapd.json");
  cmd->add_option("--mounting", o->mounting,
                  "the head's mounting: horizontal, vertical_athwartships, vertical_fore_aft");
  cmd->add_flag("--force", o->force, "replace the output file if it exists");
  cmd->callback([&action, o] { action = [o] { return run_map(*o); }; });
}

}  // namespace cavemap::tools
