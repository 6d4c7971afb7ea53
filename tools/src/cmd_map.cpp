// cavemap map FILE -o MAP: build a map offline, with the daemon's pipeline (the `map` section of
// cavemapd.json, a RaySource, the beam model), as fast as the machine allows.
//
// Two inputs:
// - Acquisition logs (one or more files of a run, in order): the rays the live daemon's pose
//   estimator placed, as logged on /map/rays, integrated with the map settings of the log's
//   config event (or --config). This reproduces the live map exactly: same rays, same order,
//   same code (docs/map.md "Reproducing the live map"). With --localise, the logs' device bytes
//   instead: the pose estimator and the localisation filter re-run (map_localise.hpp).
// - A raw capture of the sonar's bytes, decoded with a registered wire format (--format, as
//   `cavemap decode`), every ping placed with map.fixed_pose and the --mounting given.
//
// --refine (logs, the fan model) integrates the same rays a second time into a fresh map, each
// judged against the first pass's finished map: the fan's evidence then goes where the whole
// survey, not only the pings before it, says the walls are (docs/map.md, "Refinement").

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/mapping/map_builder.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/placed_ray_codec.hpp"
#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/acqlog/mcap_reader.hpp"
#include "cavemap/protocol/wire_formats.hpp"
#include "map_localise.hpp"
#include "map_refine.hpp"
#include "mapped_file.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

struct MapOptions {
  std::vector<std::string> inputs;
  std::string output;
  std::string driver;
  std::string options = "{}";
  std::string config;
  std::string mounting = "horizontal";
  bool force = false;
  bool refine = false;
  bool localise = false;
  std::optional<std::uint64_t> seed;
  std::optional<std::uint32_t> particles;
  std::string track;
};

// An acquisition log begins with the MCAP magic (docs/protocols/mcap.md).
constexpr std::array<std::uint8_t, 8> kMcapMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

// The "map" section of a whole cavemapd.json (a file, or the config a log recorded).
mapping::MapConfig map_section(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw CommandError(fmt::format("{}: not a JSON object", where));
  if (!j.contains("map")) return {};
  try {
    protocol::ConfigNode map_json(j.at("map"), "map");
    return mapping::parse_map_config(map_json);
  } catch (const protocol::ConfigError& e) {
    throw CommandError(fmt::format("{}: {}", where, e.what()));
  }
}

mapping::MapConfig map_config(const MapOptions& o) {
  if (o.config.empty()) return {};
  std::ifstream in(o.config);
  if (!in) throw CommandError(fmt::format("{}: cannot open", o.config));
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false, /*ignore_comments=*/true);
  if (j.is_discarded() || !j.is_object()) {
    throw CommandError(fmt::format("{}: not valid JSON", o.config));
  }
  return map_section(j, o.config);
}

// The placed rays of a log and the config it recorded, in file order.
class LoggedRays final : public protocol::mcap::McapVisitor {
 public:
  void on_channel(const protocol::mcap::Channel& c) override {
    if (c.topic == protocol::acqlog::kPlacedRaysTopic) rays_channels.insert(c.id);
    if (c.topic == protocol::acqlog::kEventsTopic) events_channels.insert(c.id);
    if (c.topic == protocol::acqlog::kAnchorTopic) anchor_channels.insert(c.id);
  }
  void on_message(const protocol::mcap::MessageView& m, const protocol::mcap::Channel&,
                  const protocol::mcap::MessagePosition&) override {
    if (rays_channels.count(m.channel_id) != 0) {
      rays.emplace_back(m.data.begin(), m.data.end());
    } else if (!anchor && anchor_channels.count(m.channel_id) != 0) {
      const auto j = nlohmann::json::parse(m.data.begin(), m.data.end(), nullptr, false);
      if (j.is_object() && j.contains("lat_deg") && j["lat_deg"].is_number() &&
          j.contains("lon_deg") && j["lon_deg"].is_number() && j.contains("height_m") &&
          j["height_m"].is_number()) {
        anchor = mapping::GeoAnchor{j["lat_deg"].get<double>(), j["lon_deg"].get<double>(),
                                    j["height_m"].get<double>()};
      }
    } else if (!config && events_channels.count(m.channel_id) != 0) {
      const auto j = nlohmann::json::parse(m.data.begin(), m.data.end(), nullptr, false);
      if (j.is_object() && j.value("type", "") == "config" && j.contains("config")) {
        config = j.at("config");
      }
    }
  }
  std::set<std::uint16_t> rays_channels, events_channels, anchor_channels;
  std::optional<mapping::GeoAnchor> anchor;
  std::vector<std::vector<std::uint8_t>> rays;
  std::optional<nlohmann::json> config;
};

int run_map_logs(const MapOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<mapping::MapConfig> config;
  if (!o.config.empty()) config = map_config(o);
  std::optional<mapping::MapBuilder> builder;
  std::vector<mapping::PlacedRay> kept;  // for the second pass of --refine
  std::uint64_t bad = 0;
  std::string first_bad;
  for (const std::string& input : o.inputs) {
    auto file = MappedFile::open(input);
    if (!file) throw CommandError(file.error());
    LoggedRays logged;
    auto scanned = protocol::mcap::scan(file->bytes(), logged);
    if (!scanned) throw CommandError(fmt::format("{}: {}", input, scanned.error().message));
    if (!scanned->complete) {
      std::fprintf(stderr, "cavemap map: %s is unfinished; using what it holds\n", input.c_str());
    }
    if (!config) {
      config = logged.config ? map_section(*logged.config, input + " (its config event)")
                             : mapping::MapConfig{};
    }
    if (!builder) builder.emplace(*config);
    // As the live map worker: a map without a configured anchor takes the pose estimator's.
    if (logged.anchor && !builder->map().params().anchor) builder->map().set_anchor(logged.anchor);
    for (const auto& bytes : logged.rays) {
      auto ray = mapping::decode_placed_ray(bytes);
      if (!ray) {
        if (bad++ == 0) first_bad = ray.error();
        continue;
      }
      builder->add(*ray);
      if (o.refine) kept.push_back(std::move(*ray));
    }
  }
  if (bad != 0) {
    std::fprintf(stderr, "cavemap map: %llu logged rays could not be read (first: %s)\n",
                 static_cast<unsigned long long>(bad), first_bad.c_str());
  }
  if (builder->stats().rays == 0) {
    throw CommandError(fmt::format(
        "{}: no placed rays on {} (a log from before rays were logged, or a run without a pose "
        "estimator: give a raw sonar capture with --format instead)",
        o.inputs.front(), protocol::acqlog::kPlacedRaysTopic));
  }
  std::optional<mapping::MapBuilder> refined;
  mapping::OctreeMap& map =
      o.refine ? refine_pass(*config, *builder, kept, refined) : builder->finish();
  mapping::MapBuilder& done = refined ? *refined : *builder;
  auto saved = mapping::save_map(map.snapshot(), o.output);
  if (!saved) throw CommandError(saved.error());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const mapping::MapStats st = map.stats(true);
  std::printf(
      "%s: %llu rays from %zu log file(s)%s (%llu refused), %llu cell updates, %llu known cells "
      "in %llu bricks, %.1f s\n",
      o.output.c_str(), static_cast<unsigned long long>(builder->stats().rays), o.inputs.size(),
      o.refine ? ", two passes" : "",
      static_cast<unsigned long long>(builder->stats().rays_refused),
      static_cast<unsigned long long>(done.stats().cell_updates),
      static_cast<unsigned long long>(st.known_cells), static_cast<unsigned long long>(st.bricks),
      seconds);
  return 0;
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

bool is_log(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CommandError(fmt::format("{}: cannot open", path));
  std::array<std::uint8_t, 8> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  return in.gcount() == 8 && head == kMcapMagic;
}

int run_map(const MapOptions& o) {
  if (std::filesystem::exists(o.output) && !o.force) {
    throw CommandError(fmt::format("{} exists (--force replaces it)", o.output));
  }
  std::size_t logs = 0;
  for (const auto& input : o.inputs)
    if (is_log(input)) ++logs;
  if (o.localise) {
    if (logs != o.inputs.size()) throw CommandError("--localise reads acquisition logs only");
    return run_map_localise(
        MapLocaliseOptions{o.inputs, o.output, o.config, o.seed, o.particles, o.track, o.refine});
  }
  if (o.seed || o.particles || !o.track.empty()) {
    throw CommandError("--seed, --particles and --track apply with --localise only");
  }
  if (logs == o.inputs.size()) return run_map_logs(o);
  if (o.refine) {
    throw CommandError(
        "--refine works on acquisition logs (their logged rays), not on a raw "
        "capture");
  }
  if (logs != 0 || o.inputs.size() != 1) {
    throw CommandError("give acquisition logs (any number), or one raw sonar capture");
  }
  const std::string& input = o.inputs.front();
  std::ifstream in(input, std::ios::binary);
  if (!in) throw CommandError(fmt::format("{}: cannot open", input));
  if (o.driver.empty()) {
    throw CommandError("a raw capture needs --format (the wire format of its bytes)");
  }
  const protocol::WireFormat* format = protocol::find_wire_format(o.driver);
  if (format == nullptr) {
    std::string known;
    for (const auto& f : protocol::wire_formats())
      known += (known.empty() ? "" : ", ") + std::string(f.name);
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
  const auto total = std::filesystem::file_size(input);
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
      std::fprintf(stderr, "\r  %5.1f %%  %llu rays",
                   100.0 * static_cast<double>(done) /
                       static_cast<double>(std::max<std::uintmax_t>(total, 1)),
                   static_cast<unsigned long long>(builder.stats().rays));
      last_report = now;
    }
  }
  if (in.bad()) throw CommandError(fmt::format("{}: read error", input));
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
  cmd->add_option("input", o->inputs,
                  "acquisition log files of one run, in order; or one raw sonar capture")
      ->required();
  cmd->add_option("-o,--output", o->output, "the map file to write (.cvm)")->required();
  cmd->add_option("--format,--driver", o->driver, "the capture's wire format (as cavemap decode)");
  cmd->add_option("--options", o->options, "decoder options as a JSON object");
  cmd->add_option("--config", o->config,
                  "take the map settings (the \"map\" section) from this cavemapd.json");
  cmd->add_option("--mounting", o->mounting,
                  "the head's mounting: horizontal, vertical_athwartships, vertical_fore_aft");
  cmd->add_flag("--force", o->force, "replace the output file if it exists");
  cmd->add_flag("--refine", o->refine,
                "logs only: a second pass over the rays (the logged ones, or with --localise the "
                "re-placed ones), judged against the first pass's map (the fan model; sharper "
                "walls, less coverage: docs/map.md)");
  cmd->add_flag("--localise", o->localise,
                "re-run the pose estimator and the localisation filter from the logs' device "
                "bytes (docs/localisation.md)");
  cmd->add_option("--seed", o->seed, "with --localise: the filter's seed (localise.seed)");
  cmd->add_option("--particles", o->particles,
                  "with --localise: the particle count (localise.particles)");
  cmd->add_option("--track", o->track,
                  "with --localise: write the raw and corrected pose at every ray to this CSV");
  cmd->callback([&action, o] { action = [o] { return run_map(*o); }; });
}

}  // namespace cavemap::tools
