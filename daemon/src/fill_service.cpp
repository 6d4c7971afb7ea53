#include "cavemap/daemon/fill_service.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <compare>
#include <system_error>
#include <vector>

#include <fmt/chrono.h>
#include <fmt/format.h>
#include <boost/asio/post.hpp>

#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/storage_guard.hpp"
#include "cavemap/mapping/fill_config.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/wall_fill.hpp"
#include "cavemap/protocol/common/log.hpp"

namespace cavemap::daemon {
namespace {

constexpr std::string_view kPrefix = "fill-";
constexpr std::string_view kSuffix = ".cvm";

// A name this service writes, fill-<YYYYmmddTHHMMSS.mmmZ>-v<version>[-<n>].cvm, as its age: the
// time, then the version, then the counter. Other files are never pruned.
struct FillFileAge {
  std::string stamp;
  std::uint64_t version = 0, counter = 1;
  friend auto operator<=>(const FillFileAge&, const FillFileAge&) = default;
};

std::optional<FillFileAge> fill_file_age(const std::string& name) {
  constexpr std::size_t kStamp = 20;  // 20261213T001500.123Z
  if (!name.starts_with(kPrefix) || !name.ends_with(kSuffix)) return std::nullopt;
  std::string_view rest(name);
  rest.remove_prefix(kPrefix.size());
  rest.remove_suffix(kSuffix.size());
  if (rest.size() < kStamp + 3 || rest.substr(kStamp, 2) != "-v") return std::nullopt;
  FillFileAge age{std::string(rest.substr(0, kStamp)), 0, 1};
  rest.remove_prefix(kStamp + 2);
  const auto number = [&rest](std::uint64_t& out) {
    const auto [end, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), out);
    if (ec != std::errc() || end == rest.data()) return false;
    rest.remove_prefix(static_cast<std::size_t>(end - rest.data()));
    return true;
  };
  if (!number(age.version)) return std::nullopt;
  if (!rest.empty() && (rest.front() != '-' || (rest.remove_prefix(1), !number(age.counter)))) {
    return std::nullopt;
  }
  if (!rest.empty()) return std::nullopt;
  return age;
}

}  // namespace

FillService::FillService(AppContext& context, mapping::MapConfig config, SnapshotSource source)
    : context_(context),
      config_(std::move(config)),
      source_(std::move(source)),
      log_(log::get("fill")) {}

FillService::~FillService() {
  stop();
}

void FillService::start() {
  context_.api.add_command("fill", [this](const nlohmann::json& request, ApiConnection& client) {
    handle(request, client);
  });
}

void FillService::stop() {
  alive_->store(false);
  cancel_.store(true);
  if (thread_.joinable()) thread_.join();
}

void FillService::handle(const nlohmann::json& request, ApiConnection& client) {
  for (const auto& [key, value] : request.items()) {
    if (key != "cmd" && key != "token" && key != "params") {
      client.send(
          ApiServer::error(fmt::format("fill: unknown argument \"{}\" (known: params)", key)));
      return;
    }
  }
  mapping::FillParams params = config_.fill;
  if (const auto it = request.find("params"); it != request.end()) {
    auto parsed = mapping::parse_fill_params_value(*it, config_.fill);
    if (!parsed) {
      client.send(ApiServer::error(parsed.error()));
      return;
    }
    params = *parsed;
  }
  if (!alive_->load()) {
    client.send(ApiServer::error("fill: the daemon is stopping"));
    return;
  }
  if (running_.load()) {
    client.send(ApiServer::error("fill: a fill is already running; ask again when it is done"));
    return;
  }
  if (context_.storage != nullptr) {
    if (auto no = context_.storage->refuse(0)) {
      client.send(ApiServer::error("fill: " + *no));
      return;
    }
  }
  std::shared_ptr<const mapping::MapSnapshot> snapshot = source_ ? source_() : nullptr;
  if (!snapshot) {
    client.send(ApiServer::error("fill: no map yet (the map worker has not published one)"));
    return;
  }
  if (thread_.joinable()) thread_.join();  // the previous fill, finished
  running_.store(true);
  cancel_.store(false);
  std::weak_ptr<ApiConnection> who = client.shared_from_this();
  log_->info("fill of map version {} requested by client {}", snapshot->version(), client.id());
  thread_ = std::thread([this, snapshot, params, who, observer = progress_observer_] {
    Outcome outcome = run(*snapshot, params, observer);
    {
      std::lock_guard lock(mutex_);
      ++runs_;
      if (outcome.error.empty()) {
        last_file_ = outcome.file;
        last_error_.clear();
        last_stats_ = outcome.reply;
      } else {
        ++failures_;
        last_error_ = outcome.error;
      }
    }
    running_.store(false);
    boost::asio::post(context_.io, [alive = alive_, who, reply = std::move(outcome.reply)] {
      if (!alive->load()) return;
      if (auto c = who.lock(); c && c->is_open()) c->send(reply);
    });
  });
}

FillService::Outcome FillService::run(const mapping::MapSnapshot& snapshot,
                                      const mapping::FillParams& p,
                                      const std::function<void(double)>& observer) {
  Outcome o;
  try {
    mapping::FillOptions options;
    options.cancel = &cancel_;
    options.progress = observer;
    mapping::FillResult r = mapping::fill_walls(snapshot, p, options);
    const std::filesystem::path path = fresh_name(snapshot.version());
    mapping::MapSnapshot layer = r.fill.snapshot();
    const std::vector<std::uint8_t> bytes = mapping::encode_map(layer);
    const auto no =
        context_.storage != nullptr ? context_.storage->refuse(bytes.size()) : std::nullopt;
    if (no) {
      o.error = *no;
    } else if (auto w = mapping::write_file_atomically(path, bytes); !w) {
      o.error = w.error();
    } else {
      o.file = path.filename().string();
      nlohmann::json reply = mapping::to_json(r.stats);
      reply["class"] = "FILL";
      reply["file"] = o.file;
      reply["bytes"] = bytes.size();
      reply["map_version"] = snapshot.version();
      reply["params"] = mapping::to_json(p);
      o.reply = std::move(reply);
      {
        std::lock_guard lock(mutex_);
        last_layer_ = std::make_shared<const mapping::MapSnapshot>(std::move(layer));
      }
      log_->info("filled {} cells of map version {} in {:.2f} s: {}", r.stats.cells_filled,
                 snapshot.version(), r.stats.seconds, o.file);
      prune();
    }
  } catch (const mapping::FillCancelled& e) {
    o.error = e.what();
  } catch (const std::exception& e) {
    o.error = e.what();
  }
  if (!o.error.empty()) {
    log_->error("fill failed: {}", o.error);
    o.reply = ApiServer::error(fmt::format("fill failed: {}", o.error));
  }
  return o;
}

std::shared_ptr<const mapping::MapSnapshot> FillService::last_layer() const {
  std::lock_guard lock(mutex_);
  return last_layer_;
}

std::filesystem::path FillService::fresh_name(std::uint64_t version) const {
  const auto now = std::chrono::system_clock::now();
  // Milliseconds: a fill takes longer than that, so names never repeat once one is pruned.
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  const std::string stamp = fmt::format("{:%Y%m%dT%H%M%S}.{:03}Z",
                                        fmt::gmtime(std::chrono::system_clock::to_time_t(now)), ms);
  const std::filesystem::path dir = context_.config.state_dir;
  // Two fills within a second of the same version: a counter keeps both.
  std::filesystem::path path = dir / fmt::format("{}{}-v{}{}", kPrefix, stamp, version, kSuffix);
  for (int n = 2; std::filesystem::exists(path); ++n) {
    path = dir / fmt::format("{}{}-v{}-{}{}", kPrefix, stamp, version, n, kSuffix);
  }
  return path;
}

void FillService::prune() {
  std::error_code ec;
  std::vector<std::pair<FillFileAge, std::filesystem::path>> files;
  for (const auto& e : std::filesystem::directory_iterator(context_.config.state_dir, ec)) {
    if (!e.is_regular_file(ec)) continue;
    if (auto age = fill_file_age(e.path().filename().string())) files.emplace_back(*age, e.path());
  }
  if (files.size() <= config_.fill_keep_files) return;
  std::sort(files.begin(), files.end());  // oldest first
  for (std::size_t i = 0; i + config_.fill_keep_files < files.size(); ++i) {
    std::filesystem::remove(files[i].second, ec);
    if (ec) log_->warn("cannot remove old fill {}: {}", files[i].second.string(), ec.message());
  }
}

std::optional<nlohmann::json> FillService::status() const {
  std::lock_guard lock(mutex_);
  nlohmann::json j = {
      {"state", running_.load() ? "running" : "idle"},
      {"runs", runs_},
      {"failures", failures_},
      {"last_file", last_file_.empty() ? nlohmann::json() : nlohmann::json(last_file_)},
      {"last_error", last_error_}};
  if (!last_stats_.is_null()) {
    j["last_cells_filled"] = last_stats_.value("cells_filled", 0);
    j["last_seconds"] = last_stats_.value("seconds", 0.0);
  }
  return j;
}

}  // namespace cavemap::daemon
