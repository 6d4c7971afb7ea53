#include "cavemap/daemon/map_worker.hpp"

#include <system_error>

#include <fmt/chrono.h>
#include <fmt/format.h>

#include "cavemap/daemon/config.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/mapping/delay_window.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/protocol/common/log.hpp"
#include "cavemap/protocol/common/log_throttle.hpp"

namespace cavemap::daemon {
namespace {

// Counting every cell of every brick costs a pass over the map; the other figures are cheap.
constexpr auto kCellCountInterval = std::chrono::seconds(5);

std::filesystem::path with_suffix(const std::filesystem::path& p, std::string_view suffix) {
  return std::filesystem::path(p.string() + std::string(suffix));
}

std::string utc_stamp(std::chrono::system_clock::time_point t) {
  return fmt::format("{:%Y%m%dT%H%M%S}Z", fmt::gmtime(std::chrono::system_clock::to_time_t(t)));
}

}  // namespace

MapWorker::MapWorker(AppContext& context) : MapWorker(context, context.config.map) {}

MapWorker::MapWorker(AppContext& context, mapping::MapConfig config)
    : context_(context),
      config_(std::move(config)),
      log_(log::get("map")),
      file_(context.config.state_dir / config_.file) {
  stats_.queue_capacity = config_.queue_rays;
  load();
  loaded_map_ = builder_->map().snapshot();
}

MapWorker::~MapWorker() {
  stop();
}

void MapWorker::start() {
  if (thread_.joinable()) return;
  thread_ = std::thread([this] { run(); });
}

void MapWorker::set_rejected(std::uint64_t rejected) {
  std::lock_guard lock(mutex_);
  stats_.rays_rejected = rejected;
}

void MapWorker::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

bool MapWorker::submit(mapping::PlacedRay ray) {
  std::uint64_t dropped = 0;
  {
    std::lock_guard lock(mutex_);
    if (queue_.size() < config_.queue_rays) {
      queue_.push_back(std::move(ray));
      ++stats_.rays_received;
      stats_.queue_length = queue_.size();
    } else {
      dropped = ++stats_.rays_dropped;
    }
  }
  if (dropped == 0) {
    wake_.notify_one();
    return true;
  }
  if (log::kRepeatedWarning.logs(dropped)) {
    log_->warn("map queue full ({} rays): {} rays dropped so far", config_.queue_rays, dropped);
  }
  return false;
}

void MapWorker::set_anchor(const mapping::GeoAnchor& anchor) {
  {
    std::lock_guard lock(mutex_);
    pending_anchor_ = anchor;
  }
  wake_.notify_one();
}

void MapWorker::adopt_anchor(const mapping::GeoAnchor& anchor) {
  mapping::OctreeMap& map = builder_->map();
  const auto& current = map.params().anchor;
  if (!current) {
    map.set_anchor(anchor);
    log_->info("map anchored at {:.7f}, {:.7f}, {:.2f} m", anchor.lat_deg, anchor.lon_deg,
               anchor.height_m);
  } else if (!(*current == anchor)) {
    log_->warn(
        "the pose estimator's origin ({:.7f}, {:.7f}) differs from the map's ({:.7f}, {:.7f}): "
        "the map keeps its own; set pose.anchor to the map's to map into it",
        anchor.lat_deg, anchor.lon_deg, current->lat_deg, current->lon_deg);
  }
}

void MapWorker::run() {
  publish(/*count_cells=*/true);
  {
    std::lock_guard lock(mutex_);
    stats_.state = "running";
  }
  log_->info(
      "map {} ({} bricks, version {}), {} m cells, writing {}",
      stats().loaded_from.empty() ? "started empty" : "continues from " + stats().loaded_from,
      stats().map.bricks, builder_->map().version(), builder_->map().resolution(), file_.string());

  using clock = std::chrono::steady_clock;
  auto next_save = clock::now() + config_.save_interval;
  std::deque<mapping::PlacedRay> batch;
  std::optional<mapping::GeoAnchor> anchor;
  while (true) {
    bool stopping;
    {
      std::unique_lock lock(mutex_);
      const auto deadline =
          publishing_.changed() ? std::min(publishing_.next_allowed(), next_save) : next_save;
      wake_.wait_until(lock, deadline,
                       [&] { return stopping_ || !queue_.empty() || pending_anchor_.has_value(); });
      anchor.swap(pending_anchor_);
      batch.swap(queue_);
      stats_.queue_length = 0;
      stopping = stopping_;
    }
    if (anchor) {
      adopt_anchor(*anchor);
      anchor.reset();
      publishing_.mark_changed();
    }
    if (!batch.empty()) {
      integrate(batch);
      for (const mapping::PlacedRay& ray : batch) publishing_.integrated(ray.time_ns);
      batch.clear();
    }
    const auto now = clock::now();
    if (publishing_.due(now) || (stopping && publishing_.changed())) {
      publish(now - last_cell_count_ >= kCellCountInterval);
    }
    if (now >= next_save || stopping) {
      save();
      next_save = now + config_.save_interval;
    }
    if (stopping) {
      std::lock_guard lock(mutex_);
      if (queue_.empty()) break;  // rays submitted while saving: one more round
    }
  }
  {
    std::lock_guard lock(mutex_);
    stats_.state = "stopped";
  }
  // `cavemap demo` takes a run's totals from this line (tools/src/cmd_demo.cpp): keep its form.
  log_->info("map stopped at version {}, {} rays integrated, {} dropped", builder_->map().version(),
             stats().rays_integrated, stats().rays_dropped);
}

void MapWorker::load() {
  const mapping::MapParams wanted = config_.map_params();
  builder_.emplace(config_, mapping::OctreeMap(wanted));
  loaded_anchor_ = wanted.anchor;
  for (const auto& candidate : {file_, with_suffix(file_, ".prev")}) {
    std::error_code ec;
    if (!std::filesystem::exists(candidate, ec)) continue;
    auto loaded = mapping::load_map<mapping::kDefaultBrickLog2>(candidate);
    if (!loaded) {
      // Never delete a survey's map: move it aside for a human, and try the previous one.
      const auto aside =
          with_suffix(candidate, ".corrupt-" + utc_stamp(std::chrono::system_clock::now()));
      std::filesystem::rename(candidate, aside, ec);
      log_->error("cannot continue from {}: {}; moved it to {}", candidate.string(), loaded.error(),
                  ec ? "(rename failed: " + ec.message() + ")" : aside.string());
      std::lock_guard lock(mutex_);
      stats_.load_error = loaded.error();
      continue;
    }
    if (loaded->resolution() != wanted.resolution_m) {
      log_->warn(
          "{} has {} m cells, the configuration {} m: continuing at {} m (move the file "
          "away to start a new map)",
          candidate.string(), loaded->resolution(), wanted.resolution_m, loaded->resolution());
    }
    if (!loaded->params().anchor && wanted.anchor) loaded->set_anchor(wanted.anchor);
    saved_version_ = loaded->version() - 1;
    loaded_anchor_ = loaded->params().anchor;
    builder_.emplace(config_, std::move(*loaded));
    std::lock_guard lock(mutex_);
    stats_.loaded_from = candidate.string();
    return;
  }
}

void MapWorker::integrate(std::deque<mapping::PlacedRay>& batch) {
  const mapping::MapBuilderStats before = builder_->stats();
  for (const mapping::PlacedRay& ray : batch) builder_->add(ray);
  const mapping::MapBuilderStats& after = builder_->stats();
  const std::uint64_t refused = after.rays_refused - before.rays_refused;
  std::lock_guard lock(mutex_);
  if (refused > 0 && stats_.rays_refused == 0) {
    log_->warn("a ray with impossible geometry was refused by the sensor model; counting");
  }
  stats_.rays_integrated += (after.rays - before.rays) - refused;
  stats_.rays_refused += refused;
  stats_.cell_updates += after.cell_updates - before.cell_updates;
}

void MapWorker::publish(bool count_cells) {
  const auto start = std::chrono::steady_clock::now();
  const auto cpu0 = PublishPolicy::thread_cpu_time();
  mapping::MapSnapshot snap = builder_->map().snapshot();
  std::optional<mapping::MapSnapshot> to_count;  // O(1) copy: the same version
  if (count_cells) to_count = snap;
  const mapping::MapStats st = snap.stats(false);
  slot_.publish(std::move(snap));
  publishing_.published(start, PublishPolicy::thread_cpu_time() - cpu0);
  {
    std::lock_guard lock(mutex_);
    publishing_.count_delays(std::chrono::system_clock::now(), ping_to_visible_);
    stats_.publish_interval = publishing_.interval();
    const std::uint64_t known = stats_.map.known_cells;  // as last counted
    stats_.map = st;
    stats_.map.known_cells = known;
    ++stats_.publications;
    stats_.rays_published = stats_.rays_integrated;  // this thread integrated them all into `snap`
  }
  // Counting every cell is a pass over the map every few seconds: after the publication, so
  // that it delays no ray's visibility, and not counted as the publication's cost.
  if (to_count) {
    last_cell_count_ = start;
    const std::uint64_t known = to_count->stats(true).known_cells;
    std::lock_guard lock(mutex_);
    stats_.map.known_cells = known;
  }
}

void MapWorker::save() {
  const auto snap = slot_.latest();
  if (!snap || snap->version() == saved_version_) return;  // nothing new since the last save
  const auto t0 = std::chrono::steady_clock::now();
  std::error_code ec;
  std::filesystem::create_directories(file_.parent_path(), ec);
  const std::vector<std::uint8_t> bytes = mapping::encode_map(*snap);
  // Keep the previous save: if this one is ever found damaged, the map continues from that.
  if (std::filesystem::exists(file_, ec)) {
    std::filesystem::rename(file_, with_suffix(file_, ".prev"), ec);
  }
  const auto written = mapping::write_file_atomically(file_, bytes);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::lock_guard lock(mutex_);
  if (!written) {
    if (stats_.last_save_error != written.error())
      log_->error("map not saved: {}", written.error());
    stats_.last_save_error = written.error();
    return;
  }
  if (!stats_.last_save_error.empty()) log_->info("map saved again to {}", file_.string());
  saved_version_ = snap->version();
  stats_.last_save_error.clear();
  stats_.last_save = std::chrono::system_clock::now();
  stats_.last_save_ms = ms;
  stats_.last_save_bytes = bytes.size();
  ++stats_.saves;
}

MapWorkerStats MapWorker::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

std::optional<nlohmann::json> MapWorker::status() const {
  const MapWorkerStats s = stats();
  mapping::DelayFigures ping_to_visible;
  {
    std::lock_guard lock(mutex_);
    ping_to_visible = ping_to_visible_.figures();
  }
  nlohmann::json last_save = nullptr;
  if (s.last_save) {
    last_save = {
        {"utc", fmt::format("{:%Y-%m-%dT%H:%M:%S}Z",
                            fmt::gmtime(std::chrono::system_clock::to_time_t(*s.last_save)))},
        {"duration_ms", s.last_save_ms},
        {"bytes", s.last_save_bytes}};
  }
  return nlohmann::json{
      {"state", s.state},
      {"resolution_m", config_.resolution_m},
      {"brick_side", mapping::OctreeMap::kBrickSide},
      {"version", s.map.version},
      {"bricks", s.map.bricks},
      {"known_cells", s.map.known_cells},
      {"memory_bytes", s.map.bytes},
      {"rays",
       {{"received", s.rays_received},
        {"integrated", s.rays_integrated},
        {"dropped", s.rays_dropped},
        {"rejected", s.rays_rejected},
        {"refused", s.rays_refused}}},
      {"cell_updates", s.cell_updates},
      {"publications", s.publications},
      {"publish_interval_ms",
       std::chrono::duration<double, std::milli>(s.publish_interval).count()},
      {"delay_ms", {{"ping_to_visible", mapping::to_json(ping_to_visible)}}},
      {"queue", {{"length", s.queue_length}, {"capacity", s.queue_capacity}}},
      {"file", file_.string()},
      {"saves", s.saves},
      {"last_save", last_save},
      {"save_error",
       s.last_save_error.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.last_save_error)},
      {"loaded_from",
       s.loaded_from.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.loaded_from)},
      {"load_error", s.load_error.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.load_error)},
  };
}

std::string MapWorker::status_line() const {
  const MapWorkerStats s = stats();
  return fmt::format("map {:.2f} M cells, {} dropped", static_cast<double>(s.map.known_cells) / 1e6,
                     s.rays_dropped);
}

}  // namespace cavemap::daemon
