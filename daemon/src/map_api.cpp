#include "cavemap/daemon/map_api.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <filesystem>

#include <fmt/chrono.h>
#include <fmt/format.h>
#include <boost/asio/post.hpp>

#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/map_worker.hpp"
#include "cavemap/daemon/storage_guard.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/map_params_json.hpp"
#include "cavemap/protocol/api/base64.hpp"
#include "cavemap/protocol/api/request.hpp"
#include "cavemap/protocol/api/slice_request.hpp"
#include "cavemap/protocol/common/log.hpp"

namespace cavemap::daemon {
namespace {

using Clock = std::chrono::steady_clock;
using protocol::api::base64_encode;

// How often the loop looks for a newly published snapshot for the `map` stream: the stream's
// maximum rate, so no publication is seen later than one event interval.
constexpr auto kMapPollInterval = std::chrono::milliseconds(100);
constexpr double kMapStreamMaxHz = 10;
constexpr double kMapStreamDefaultHz = 1;
// Room kept in a client's queue for what is already there (events, other replies).
constexpr std::size_t kReplyHeadroom = 64 * 1024;
// A changed brick in a CHANGES reply: its base64 cells plus the key and version around them.
constexpr std::size_t kBrickJsonOverhead = 96;

nlohmann::json key_box_json(const std::optional<mapping::KeyBox>& box, double res) {
  if (!box) return nullptr;
  const auto m = [res](std::int32_t k) { return static_cast<double>(k) * res; };
  return {{"min", {m(box->lo.x), m(box->lo.y), m(box->lo.z)}},
          {"max", {m(box->hi.x + 1), m(box->hi.y + 1), m(box->hi.z + 1)}}};
}

tl::expected<std::int64_t, std::string> integer_arg(const nlohmann::json& body,
                                                    std::string_view name, std::int64_t fallback,
                                                    std::int64_t min, std::int64_t max) {
  const auto it = body.find(name);
  if (it == body.end()) return fallback;
  if (!it->is_number_integer() && !it->is_number_unsigned()) {
    return tl::unexpected(fmt::format("\"{}\" must be an integer", name));
  }
  if (it->is_number_unsigned() && it->get<std::uint64_t>() > static_cast<std::uint64_t>(max)) {
    return tl::unexpected(fmt::format("\"{}\": {} is out of range ({}..{})", name,
                                      it->get<std::uint64_t>(), min, max));
  }
  const auto v = it->get<std::int64_t>();
  if (v < min || v > max) {
    return tl::unexpected(fmt::format("\"{}\": {} is out of range ({}..{})", name, v, min, max));
  }
  return v;
}

std::string utc_stamp() {
  return fmt::format(
      "{:%Y%m%dT%H%M%S}Z",
      fmt::gmtime(std::chrono::system_clock::to_time_t(std::chrono::system_clock::now())));
}

}  // namespace

MapApi::MapApi(AppContext& context, MapWorker* worker)
    : context_(context), worker_(worker), log_(log::get("api")), poll_timer_(context.io) {}

MapApi::~MapApi() {
  stop();
}

void MapApi::start() {
  if (started_) return;
  started_ = true;
  register_commands();
  context_.watch.add_stream("map", kMapStreamMaxHz, kMapStreamDefaultHz,
                            "a new map snapshot: version, bricks changed (MAP)");
  queries_.start();
  poll_for_map_events();
}

void MapApi::stop() {
  poll_timer_.cancel();
  // Shutdown never waits on a query: the one running stops at its next row of cells.
  queries_.stop();
}

void MapApi::register_commands() {
  const auto bind = [this](void (MapApi::*fn)(const nlohmann::json&, ApiConnection&)) {
    return [this, fn](const nlohmann::json& r, ApiConnection& c) { (this->*fn)(r, c); };
  };
  context_.api.add_command("map_info", bind(&MapApi::on_map_info));
  context_.api.add_command("slice", bind(&MapApi::on_slice));
  context_.api.add_command("changes", bind(&MapApi::on_changes));
  context_.api.add_command("snapshot", bind(&MapApi::on_snapshot));
}

tl::expected<MapApi::SnapshotPtr, std::string> MapApi::latest() const {
  if (worker_ == nullptr) {
    return tl::unexpected(
        std::string("no map: the map is disabled in the configuration (map.enabled)"));
  }
  auto snap = worker_->snapshot();
  if (!snap) return tl::unexpected(std::string("no map yet: the map worker is still loading"));
  return snap;
}

std::size_t MapApi::reply_budget() const {
  const std::size_t q = context_.config.api.max_queue_bytes;
  return q > 2 * kReplyHeadroom ? q - kReplyHeadroom : q / 2;
}

std::string render_reply(const MapReply& reply) {
  std::string line = reply.object.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (!reply.cells_base64.empty() && line.size() >= 2 && line.back() == '}') {
    line.pop_back();
    line += ",\"cells\":\"";
    line += reply.cells_base64;
    line += "\"}";
  }
  line.push_back('\n');
  return line;
}

void MapApi::enqueue(ApiConnection& client, std::string command, std::function<MapReply()> work) {
  const std::uint64_t id = client.id();
  bool reserved = false;  // a place among the client's waiting queries
  {
    std::lock_guard lock(mutex_);
    std::size_t& mine = waiting_[id];
    reserved = mine < kMaxQueuedQueriesPerClient;
    if (reserved) ++mine;
  }
  if (reserved &&
      queries_.submit([this, q = Query{client.weak_from_this(), id, std::move(command),
                                       std::move(work)}]() mutable { run_query(std::move(q)); })) {
    return;
  }
  {
    std::lock_guard lock(mutex_);
    if (reserved) release_waiting(id);  // the thread's queue was full: give the place back
    ++refused_busy_;
  }
  client.send(ApiServer::error(fmt::format(
      "busy: map requests are waiting (at most {} in all, {} per client); try again when "
      "the replies have come",
      kMaxQueuedQueries, kMaxQueuedQueriesPerClient)));
}

void MapApi::release_waiting(std::uint64_t client_id) {
  const auto it = waiting_.find(client_id);
  if (it != waiting_.end() && --it->second == 0) waiting_.erase(it);
}

void MapApi::run_query(Query q) {
  {
    std::lock_guard lock(mutex_);
    release_waiting(q.client_id);
  }
  // A client that left while its request waited costs nothing more.
  if (q.client.expired()) return;
  const auto t0 = Clock::now();
  MapReply reply;
  try {
    reply = q.work();
  } catch (const std::exception& e) {
    log_->error("map request \"{}\" failed: {}", q.command, e.what());
    reply = {ApiServer::error(fmt::format("command \"{}\" failed: {}", q.command, e.what())), {}};
  }
  // Rendered here, off the loop: a slice's line is megabytes.
  std::string line = render_reply(reply);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  {
    std::lock_guard lock(mutex_);
    ++served_;
    last_query_ms_ = ms;
    last_query_ = q.command;
  }
  boost::asio::post(context_.io, [client = std::move(q.client), line = std::move(line)]() mutable {
    if (auto c = client.lock(); c && c->is_open()) c->send_line(std::move(line));
  });
}

const std::optional<mapping::KeyBox>& MapApi::known_box(const mapping::MapSnapshot& snap) {
  if (!box_valid_ || box_lineage_ != snap.lineage() || box_version_ != snap.version()) {
    box_ = mapping::known_cell_box(snap);
    box_lineage_ = snap.lineage();
    box_version_ = snap.version();
    box_valid_ = true;
  }
  return box_;
}

// --- map_info ----------------------------------------------------------------------------------

void MapApi::on_map_info(const nlohmann::json&, ApiConnection& client) {
  auto snap = latest();
  if (!snap) return client.send(ApiServer::error(snap.error()));
  enqueue(client, "map_info", [this, snap = *snap] {
    const mapping::MapStats st = snap->stats(/*count_cells=*/true);
    return MapReply{nlohmann::json{
                        {"class", "MAP_INFO"},
                        {"version", snap->version()},
                        {"lineage", mapping::lineage_string(snap->lineage())},
                        {"params", mapping::map_params_json(snap->params())},
                        {"resolution_m", snap->resolution()},
                        {"bounds", key_box_json(known_box(*snap), snap->resolution())},
                        {"bricks", st.bricks},
                        {"inner_nodes", st.inner_nodes},
                        {"known_cells", st.known_cells},
                        {"allocated_cells", st.bricks * mapping::MapSnapshot::Geometry::kCells},
                        {"memory_bytes", st.bytes},
                    },
                    {}};
  });
}

// --- slice -------------------------------------------------------------------------------------

void MapApi::on_slice(const nlohmann::json& body, ApiConnection& client) {
  namespace api = protocol::api;
  const auto fail = [&](const std::string& m) { client.send(ApiServer::error("slice: " + m)); };
  const auto args = api::parse_slice_request(body);
  if (!args) return fail(args.error());
  mapping::SliceRequest req;
  switch (args->axis) {
    case api::SliceAxisArg::x:
      req.axis = mapping::SliceAxis::x;
      break;
    case api::SliceAxisArg::y:
      req.axis = mapping::SliceAxis::y;
      break;
    case api::SliceAxisArg::z:
      req.axis = mapping::SliceAxis::z;
      break;
  }
  req.position_m = args->position_m;
  req.bounds = args->bounds;
  req.factor = args->factor;
  req.reduce = args->reduce == api::SliceReduceArg::max ? mapping::SliceReduce::max
                                                        : mapping::SliceReduce::mean;
  // Base64 takes 4 bytes per 3 cells: the reply must fit the client's queue.
  req.max_pixels = std::min<std::uint64_t>(kMaxSlicePixels, reply_budget() / 4 * 3);
  // The work is bounded too: only the part of the bounds that holds known cells is read, and
  // at most kMaxSliceCells of it; shutdown cancels a slice between two rows of cells.
  req.clip_to_known = true;
  req.max_cells = kMaxSliceCells;
  req.cancel = queries_.cancel_flag();

  auto snap = latest();
  if (!snap) return fail(snap.error());
  enqueue(client, "slice", [this, snap = *snap, req] {
    auto slice = mapping::extract_slice(*snap, req, known_box(*snap));
    if (!slice) return MapReply{ApiServer::error("slice: " + slice.error()), {}};
    const auto axes = mapping::plane_axes(slice->axis);
    nlohmann::json j{
        {"class", "SLICE"},
        {"axis", mapping::to_string(slice->axis)},
        {"position", slice->position_m},
        {"layer", slice->layer},
        {"plane",
         {std::string(1, mapping::axis_name(axes[0])),
          std::string(1, mapping::axis_name(axes[1]))}},
        {"resolution_m", snap->resolution()},
        {"factor", slice->factor},
        {"reduce", mapping::to_string(slice->reduce)},
        {"pixel_m", slice->pixel_m},
        {"origin", {slice->origin_u, slice->origin_v}},
        {"width", slice->width},
        {"height", slice->height},
        {"version", snap->version()},
        {"lineage", mapping::lineage_string(snap->lineage())},
        {"params", mapping::map_params_json(snap->params())},
        {"encoding", "base64"},
    };
    return MapReply{std::move(j), base64_encode(slice->cells)};
  });
}

// --- changes -----------------------------------------------------------------------------------

void MapApi::on_changes(const nlohmann::json& body, ApiConnection& client) {
  const auto fail = [&](const std::string& m) { client.send(ApiServer::error("changes: " + m)); };
  std::uint64_t since = 0;
  if (const auto it = body.find("since"); it != body.end()) {
    if (!it->is_number_unsigned() && !(it->is_number_integer() && it->get<std::int64_t>() >= 0)) {
      return fail("\"since\" must be a map version (an integer ≥ 0)");
    }
    since = it->get<std::uint64_t>();
  }
  std::optional<std::uint64_t> lineage;
  if (const auto it = body.find("lineage"); it != body.end()) {
    const std::string s = it->is_string() ? it->get<std::string>() : std::string();
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v, 16);
    if (s.empty() || s.size() > 16 || ec != std::errc() || end != s.data() + s.size()) {
      return fail("\"lineage\" must be the 16 hex digits a MAP_INFO, MAP or CHANGES gave");
    }
    lineage = v;
  }
  if (since > 0 && !lineage) {
    return fail("\"since\" needs the \"lineage\" that version belongs to");
  }
  std::optional<mapping::BrickKey> after;
  if (const auto it = body.find("after"); it != body.end()) {
    if (!it->is_array() || it->size() != 3 ||
        !std::all_of(it->begin(), it->end(), [](const auto& v) {
          return v.is_number_integer() && v.template get<std::int64_t>() >= INT32_MIN &&
                 v.template get<std::int64_t>() <= INT32_MAX;
        })) {
      return fail("\"after\" must be the [x, y, z] brick key a CHANGES reply gave as \"next\"");
    }
    after = mapping::BrickKey{(*it)[0].get<std::int32_t>(), (*it)[1].get<std::int32_t>(),
                              (*it)[2].get<std::int32_t>()};
  }
  const auto max_bricks =
      integer_arg(body, "max_bricks", kDefaultChangesBricks, 1, kMaxChangesBricks);
  if (!max_bricks) return fail(max_bricks.error());
  auto snap = latest();
  if (!snap) return fail(snap.error());

  constexpr std::size_t kBrickCells = mapping::MapSnapshot::Geometry::kCells;
  const std::size_t per_brick = (kBrickCells + 2) / 3 * 4 + kBrickJsonOverhead;
  const std::size_t limit = std::min<std::size_t>(
      static_cast<std::size_t>(*max_bricks), std::max<std::size_t>(1, reply_budget() / per_brick));
  enqueue(client, "changes", [snap = *snap, since, lineage, after, limit] {
    // Another lineage (a restart from a file, a new map) or a version from the future: the
    // client's mirror cannot be patched, it starts again from nothing.
    const bool resync = lineage && (*lineage != snap->lineage() || since > snap->version());
    const std::uint64_t from = resync ? 0 : since;
    nlohmann::json bricks = nlohmann::json::array();
    std::optional<mapping::BrickKey> last;
    bool complete = true;
    snap->for_each_brick_changed_since(from, [&](const mapping::BrickView<3>& b) {
      if (!complete) return;
      if (after && !mapping::brick_order_less(*after, b.key)) return;
      if (bricks.size() == limit) {
        complete = false;
        return;
      }
      bricks.push_back({{"key", {b.key.x, b.key.y, b.key.z}},
                        {"version", b.version},
                        {"cells", base64_encode({b.cells, kBrickCells})}});
      last = b.key;
    });
    nlohmann::json next = nullptr;
    if (!complete && last) next = {last->x, last->y, last->z};
    return MapReply{nlohmann::json{{"class", "CHANGES"},
                                   {"version", snap->version()},
                                   {"lineage", mapping::lineage_string(snap->lineage())},
                                   {"since", from},
                                   {"resync", resync},
                                   {"params", mapping::map_params_json(snap->params())},
                                   {"complete", complete},
                                   {"next", next},
                                   {"bricks", std::move(bricks)}},
                    {}};
  });
}

// --- snapshot ----------------------------------------------------------------------------------

void MapApi::on_snapshot(const nlohmann::json& body, ApiConnection& client) {
  // The server names the file: a client never chooses a path on the survey laptop.
  for (const char* forbidden : {"file", "path", "name"}) {
    if (body.contains(forbidden)) {
      return client.send(ApiServer::error(fmt::format(
          "snapshot: \"{}\" is not accepted: the daemon names the file in its state directory",
          forbidden)));
    }
  }
  auto snap = latest();
  if (!snap) return client.send(ApiServer::error("snapshot: " + snap.error()));
  if (context_.storage != nullptr) {
    if (auto no = context_.storage->refuse(0))
      return client.send(ApiServer::error("snapshot: " + *no));
  }
  enqueue(client, "snapshot", [this, snap = *snap] {
    const std::filesystem::path dir = context_.config.state_dir / "snapshots";
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
      return MapReply{ApiServer::error(fmt::format("snapshot: cannot create {}: {}", dir.string(),
                                                   ec.message())),
                      {}};
    }
    const std::string name = fmt::format("map-{}-v{}.cvm", utc_stamp(), snap->version());
    const auto t0 = Clock::now();
    const std::vector<std::uint8_t> bytes = mapping::encode_map(*snap);
    if (context_.storage != nullptr) {
      if (auto no = context_.storage->refuse(bytes.size())) {
        return MapReply{ApiServer::error("snapshot: " + *no), {}};
      }
    }
    if (auto w = mapping::write_file_atomically(dir / name, bytes); !w) {
      return MapReply{ApiServer::error("snapshot: " + w.error()), {}};
    }
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    {
      std::lock_guard lock(mutex_);
      ++snapshots_written_;
    }
    log_->info("map snapshot {} written ({} bytes, version {})", name, bytes.size(),
               snap->version());
    return MapReply{nlohmann::json{{"class", "SNAPSHOT"},
                                   {"file", "snapshots/" + name},
                                   {"version", snap->version()},
                                   {"lineage", mapping::lineage_string(snap->lineage())},
                                   {"bytes", bytes.size()},
                                   {"duration_ms", ms}},
                    {}};
  });
}

// --- the map stream ----------------------------------------------------------------------------

void MapApi::poll_for_map_events() {
  poll_timer_.expires_after(kMapPollInterval);
  poll_timer_.async_wait([this](boost::system::error_code ec) {
    if (ec) return;
    if (worker_ != nullptr) {
      const auto snap = worker_->snapshot();
      if (snap &&
          (snap->version() != last_event_version_ || snap->lineage() != last_event_lineage_)) {
        if (context_.watch.watched("map")) {
          const bool same = snap->lineage() == last_event_lineage_;
          const std::uint64_t since = same ? last_event_version_ : 0;
          // Prunes every unchanged subtree: the cost is the bricks that changed.
          std::uint64_t changed = 0;
          snap->for_each_brick_changed_since(since, [&](const auto&) { ++changed; });
          const auto now = std::chrono::system_clock::now().time_since_epoch();
          context_.watch.publish("map",
                                 {{"class", "MAP"},
                                  {"version", snap->version()},
                                  {"lineage", mapping::lineage_string(snap->lineage())},
                                  {"since", since},
                                  {"bricks_changed", changed},
                                  {"time", std::chrono::duration<double>(now).count()}},
                                 Clock::now().time_since_epoch().count());
        }
        last_event_version_ = snap->version();
        last_event_lineage_ = snap->lineage();
      }
    }
    poll_for_map_events();
  });
}

std::optional<nlohmann::json> MapApi::status() const {
  std::lock_guard lock(mutex_);
  return nlohmann::json{
      {"queries_served", served_},
      {"queries_waiting", queries_.jobs_waiting()},
      {"refused_busy", refused_busy_},
      {"snapshots_written", snapshots_written_},
      {"last_query", last_query_.empty() ? nlohmann::json(nullptr) : nlohmann::json(last_query_)},
      {"last_query_ms", last_query_ms_}};
}

}  // namespace cavemap::daemon
