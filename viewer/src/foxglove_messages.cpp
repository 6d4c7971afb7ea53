#include "cavemap/viewer/foxglove_messages.hpp"

#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <unordered_map>

#include "cavemap/protocol/api/base64.hpp"

namespace cavemap::viewer::foxglove {
namespace {

using nlohmann::json;
constexpr double kDeg = mapping::kRadPerDegree;
constexpr int kFloat32 = 7;  // foxglove.NumericType FLOAT32

// --- JSON Schemas, built from small parts so each definition is written once ------------------

json number() {
  return {{"type", "number"}};
}
json integer() {
  return {{"type", "integer"}};
}
json string() {
  return {{"type", "string"}};
}
json boolean() {
  return {{"type", "boolean"}};
}
json array_of(json items) {
  return {{"type", "array"}, {"items", std::move(items)}};
}
json object(std::string_view title, std::initializer_list<std::pair<const char*, json>> props) {
  json p = json::object();
  json required = json::array();
  for (const auto& [k, v] : props) {
    p[k] = v;
    required.push_back(k);
  }
  return {{"title", title}, {"type", "object"}, {"properties", p}, {"required", required}};
}
json enumeration(std::string_view title, std::initializer_list<std::pair<const char*, int>> items) {
  json one_of = json::array();
  for (const auto& [name, value] : items) one_of.push_back({{"title", name}, {"const", value}});
  return {{"title", title}, {"oneOf", one_of}};
}
json time_schema(std::string_view title) {
  return object(title, {{"sec", integer()}, {"nsec", integer()}});
}
json vector3() {
  return object("foxglove.Vector3", {{"x", number()}, {"y", number()}, {"z", number()}});
}
json point3() {
  return object("foxglove.Point3", {{"x", number()}, {"y", number()}, {"z", number()}});
}
json quaternion() {
  return object("foxglove.Quaternion",
                {{"x", number()}, {"y", number()}, {"z", number()}, {"w", number()}});
}
json pose() {
  return object("foxglove.Pose", {{"position", vector3()}, {"orientation", quaternion()}});
}
json color() {
  return object("foxglove.Color",
                {{"r", number()}, {"g", number()}, {"b", number()}, {"a", number()}});
}
json bytes() {
  return {{"type", "string"}, {"contentEncoding", "base64"}};
}
json packed_fields() {
  return array_of(object("foxglove.PackedElementField",
                         {{"name", string()},
                          {"offset", integer()},
                          {"type", enumeration("foxglove.NumericType", {{"UNKNOWN", 0},
                                                                        {"UINT8", 1},
                                                                        {"INT8", 2},
                                                                        {"UINT16", 3},
                                                                        {"INT16", 4},
                                                                        {"UINT32", 5},
                                                                        {"INT32", 6},
                                                                        {"FLOAT32", 7},
                                                                        {"FLOAT64", 8}})}}));
}

json point_cloud_schema() {
  return object(kPointCloud, {{"timestamp", time_schema("time")},
                              {"frame_id", string()},
                              {"pose", pose()},
                              {"point_stride", integer()},
                              {"fields", packed_fields()},
                              {"data", bytes()}});
}
json grid_schema() {
  return object(kGrid,
                {{"timestamp", time_schema("time")},
                 {"frame_id", string()},
                 {"pose", pose()},
                 {"column_count", integer()},
                 {"cell_size", object("foxglove.Vector2", {{"x", number()}, {"y", number()}})},
                 {"row_stride", integer()},
                 {"cell_stride", integer()},
                 {"fields", packed_fields()},
                 {"data", bytes()}});
}
json scene_update_schema() {
  const json sized = object("", {{"pose", pose()}, {"size", vector3()}, {"color", color()}});
  json cube = sized, sphere = sized, cylinder = sized;
  cube["title"] = "foxglove.CubePrimitive";
  sphere["title"] = "foxglove.SpherePrimitive";
  cylinder["title"] = "foxglove.CylinderPrimitive";
  cylinder["properties"]["bottom_scale"] = number();
  cylinder["properties"]["top_scale"] = number();
  cylinder["required"].push_back("bottom_scale");
  cylinder["required"].push_back("top_scale");
  const json entity = object(
      "foxglove.SceneEntity",
      {{"timestamp", time_schema("time")},
       {"frame_id", string()},
       {"id", string()},
       {"lifetime", time_schema("duration")},
       {"frame_locked", boolean()},
       {"metadata",
        array_of(object("foxglove.KeyValuePair", {{"key", string()}, {"value", string()}}))},
       {"arrows", array_of(object("foxglove.ArrowPrimitive", {{"pose", pose()},
                                                              {"shaft_length", number()},
                                                              {"shaft_diameter", number()},
                                                              {"head_length", number()},
                                                              {"head_diameter", number()},
                                                              {"color", color()}}))},
       {"cubes", array_of(cube)},
       {"spheres", array_of(sphere)},
       {"cylinders", array_of(cylinder)},
       {"lines", array_of(object("foxglove.LinePrimitive",
                                 {{"type", enumeration("foxglove.LineType", {{"LINE_STRIP", 0},
                                                                             {"LINE_LOOP", 1},
                                                                             {"LINE_LIST", 2}})},
                                  {"pose", pose()},
                                  {"thickness", number()},
                                  {"scale_invariant", boolean()},
                                  {"points", array_of(point3())},
                                  {"color", color()},
                                  {"colors", array_of(color())},
                                  {"indices", array_of(integer())}}))},
       {"triangles",
        array_of(object("foxglove.TriangleListPrimitive", {{"pose", pose()},
                                                           {"points", array_of(point3())},
                                                           {"color", color()},
                                                           {"colors", array_of(color())},
                                                           {"indices", array_of(integer())}}))},
       {"texts", array_of(object("foxglove.TextPrimitive", {{"pose", pose()},
                                                            {"billboard", boolean()},
                                                            {"font_size", number()},
                                                            {"scale_invariant", boolean()},
                                                            {"color", color()},
                                                            {"text", string()}}))},
       {"models", array_of(object("foxglove.ModelPrimitive", {{"pose", pose()},
                                                              {"scale", vector3()},
                                                              {"color", color()},
                                                              {"override_color", boolean()},
                                                              {"url", string()},
                                                              {"media_type", string()},
                                                              {"data", bytes()}}))}});
  return object(
      kSceneUpdate,
      {{"deletions", array_of(object("foxglove.SceneEntityDeletion",
                                     {{"timestamp", time_schema("time")},
                                      {"type", enumeration("foxglove.SceneEntityDeletionType",
                                                           {{"MATCHING_ID", 0}, {"ALL", 1}})},
                                      {"id", string()}}))},
       {"entities", array_of(entity)}});
}
json location_fix_schema() {
  json covariance = array_of(number());
  covariance["minItems"] = 9;
  covariance["maxItems"] = 9;
  return object(
      kLocationFix,
      {{"timestamp", time_schema("time")},
       {"frame_id", string()},
       {"latitude", number()},
       {"longitude", number()},
       {"altitude", number()},
       {"position_covariance", covariance},
       {"position_covariance_type",
        enumeration("foxglove.PositionCovarianceType",
                    {{"UNKNOWN", 0}, {"APPROXIMATED", 1}, {"DIAGONAL_KNOWN", 2}, {"KNOWN", 3}})}});
}

// --- message parts ------------------------------------------------------------------------------

json vec(double x, double y, double z) {
  return {{"x", x}, {"y", y}, {"z", z}};
}
json vec(mapping::Vec3 v) {
  return vec(v.x, v.y, v.z);
}
json rgba(double r, double g, double b, double a) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}
json pose_at(mapping::Vec3 p, const std::array<double, 4>& q) {
  return {{"position", vec(p)},
          {"orientation", {{"x", q[0]}, {"y", q[1]}, {"z", q[2]}, {"w", q[3]}}}};
}
json identity_pose() {
  return pose_at({0, 0, 0}, {0, 0, 0, 1});
}

json entity(std::string_view id, std::int64_t utc_ns) {
  return {{"timestamp", timestamp(utc_ns)},
          {"frame_id", kFrame},
          {"id", id},
          {"lifetime", {{"sec", 0}, {"nsec", 0}}},  // until replaced
          {"frame_locked", false},
          {"metadata", json::array()},
          {"arrows", json::array()},
          {"cubes", json::array()},
          {"spheres", json::array()},
          {"cylinders", json::array()},
          {"lines", json::array()},
          {"triangles", json::array()},
          {"texts", json::array()},
          {"models", json::array()}};
}

// A message rendered with its big base64 field appended after the rest (nlohmann's dump would
// scan megabytes of base64 for characters to escape that base64 never has).
std::string with_data(const json& message, std::span<const std::uint8_t> data) {
  std::string text = message.dump(-1, ' ', false, json::error_handler_t::replace);
  text.pop_back();  // the closing brace
  text += ",\"data\":\"";
  text += protocol::api::base64_encode(data);
  text += "\"}";
  return text;
}

void put_float(std::vector<std::uint8_t>& out, double v) {
  const auto f = static_cast<float>(v);
  std::uint8_t raw[sizeof f];
  std::memcpy(raw, &f, sizeof f);
  out.insert(out.end(), raw, raw + sizeof f);
}

json float_field(std::string_view name, int offset) {
  return {{"name", name}, {"offset", offset}, {"type", kFloat32}};
}

std::array<double, 4> multiply(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  return {a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
          a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
          a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
          a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2]};
}

}  // namespace

std::span<const Topic> topics() {
  static constexpr std::array kAll = {kMapPoints, kMapSlice,     kPoseScene,
                                      kPoseTrack, kPoseLocation, kGpsLocation};
  return kAll;
}

const std::string& schema(std::string_view name) {
  static const std::map<std::string, std::string, std::less<>> kSchemas = {
      {std::string(kPointCloud), point_cloud_schema().dump()},
      {std::string(kGrid), grid_schema().dump()},
      {std::string(kSceneUpdate), scene_update_schema().dump()},
      {std::string(kLocationFix), location_fix_schema().dump()}};
  static const std::string kNone;
  const auto it = kSchemas.find(name);
  return it == kSchemas.end() ? kNone : it->second;
}

json timestamp(std::int64_t utc_ns) {
  const std::int64_t t = std::max<std::int64_t>(utc_ns, 0);
  return {{"sec", t / 1'000'000'000}, {"nsec", t % 1'000'000'000}};
}

std::array<double, 4> orientation(double heading_deg, double pitch_deg, double roll_deg) {
  const double yaw = (90.0 - heading_deg) * kDeg;  // counter-clockwise from east
  const double pitch = -pitch_deg * kDeg;          // about y (left): positive turns x down
  const double roll = roll_deg * kDeg;             // about x (forward): positive lifts y (port)
  const std::array<double, 4> qz{0, 0, std::sin(yaw / 2), std::cos(yaw / 2)};
  const std::array<double, 4> qy{0, std::sin(pitch / 2), 0, std::cos(pitch / 2)};
  const std::array<double, 4> qx{std::sin(roll / 2), 0, 0, std::cos(roll / 2)};
  return multiply(multiply(qz, qy), qx);
}

Cloud point_cloud(const mapping::MapSnapshot& snap, std::int64_t utc_ns,
                  const CloudOptions& options) {
  using Geometry = mapping::MapSnapshot::Geometry;
  const double res = snap.resolution();
  const mapping::LogOddsScale& scale = snap.scale();
  // Checked once a brick (a raised flag makes every later brick a no-op, so a coarsening pass
  // then finds no blocks and ends) and once before the message is written: a stopping thread
  // waits for at most one brick's work.
  const auto cancelled = [&] {
    return options.cancel != nullptr && options.cancel->load(std::memory_order_relaxed);
  };
  std::size_t occupied = 0;
  snap.for_each_brick([&](const mapping::BrickView<3>& b) {
    if (cancelled()) return;
    for (int i = 0; i < Geometry::kCells; ++i) occupied += b.cells[i] >= options.min_value ? 1 : 0;
  });
  Cloud cloud;
  std::vector<std::uint8_t> data;
  const auto emit = [&](double x, double y, double z, std::uint8_t value) {
    put_float(data, x);
    put_float(data, y);
    put_float(data, z);
    put_float(data, scale.probability(value));
    ++cloud.points;
  };
  const std::size_t max_points = std::max<std::size_t>(options.max_points, 1);
  if (occupied <= max_points) {
    data.reserve(occupied * 16);
    snap.for_each_brick([&](const mapping::BrickView<3>& b) {
      if (cancelled()) return;
      for (int i = 0; i < Geometry::kCells; ++i) {
        if (b.cells[i] < options.min_value) continue;
        const mapping::CellKey k = Geometry::cell_at(b.key, i);
        emit((k.x + 0.5) * res, (k.y + 0.5) * res, (k.z + 0.5) * res, b.cells[i]);
      }
    });
  } else {
    // Walls are surfaces: k × k × k blocks hold about k² times fewer points. Start there and
    // coarsen further until the cloud fits.
    int shift = 1;
    while ((occupied >> (2 * shift)) > max_points && shift < 10) ++shift;
    struct KeyHash {
      std::size_t operator()(const mapping::CellKey& k) const {
        return std::hash<std::uint64_t>()(
            (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.x)) << 42) ^
            (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.y)) << 21) ^
            static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.z)));
      }
    };
    std::unordered_map<mapping::CellKey, std::uint8_t, KeyHash> blocks;
    for (;; ++shift) {
      blocks.clear();
      snap.for_each_brick([&](const mapping::BrickView<3>& b) {
        if (cancelled()) return;
        for (int i = 0; i < Geometry::kCells; ++i) {
          if (b.cells[i] < options.min_value) continue;
          const mapping::CellKey k = Geometry::cell_at(b.key, i);
          std::uint8_t& v = blocks[mapping::CellKey{k.x >> shift, k.y >> shift, k.z >> shift}];
          v = std::max(v, b.cells[i]);
        }
      });
      if (blocks.size() <= max_points || shift >= 16) break;
    }
    cloud.factor = 1 << shift;
    const double block = res * cloud.factor;
    data.reserve(blocks.size() * 16);
    for (const auto& [k, v] : blocks) {
      emit((k.x + 0.5) * block, (k.y + 0.5) * block, (k.z + 0.5) * block, v);
    }
  }
  if (cancelled()) return Cloud{};
  const json message = {{"timestamp", timestamp(utc_ns)},
                        {"frame_id", kFrame},
                        {"pose", identity_pose()},
                        {"point_stride", 16},
                        {"fields",
                         {float_field("x", 0), float_field("y", 4), float_field("z", 8),
                          float_field("occupancy", 12)}}};
  cloud.json = with_data(message, data);
  return cloud;
}

std::string grid(const mapping::Slice& slice, const mapping::MapParams& params,
                 std::int64_t utc_ns) {
  const double resolution_m = params.resolution_m;
  std::vector<std::uint8_t> data;
  data.reserve(slice.cells.size() * 4);
  // The probabilities of a byte: a table, not an exp() per pixel.
  std::array<double, 256> p{};
  const mapping::LogOddsScale& scale = params.scale;
  for (int v = 0; v < 256; ++v) {
    p[static_cast<std::size_t>(v)] = v == mapping::kUnknownCell
                                         ? std::numeric_limits<double>::quiet_NaN()
                                         : scale.probability(static_cast<std::uint8_t>(v));
  }
  for (const std::uint8_t c : slice.cells) put_float(data, p[c]);
  const double height = (slice.layer + 0.5) * resolution_m;
  const json message = {{"timestamp", timestamp(utc_ns)},
                        {"frame_id", kFrame},
                        {"pose", pose_at({slice.origin_u, slice.origin_v, height}, {0, 0, 0, 1})},
                        {"column_count", slice.width},
                        {"cell_size", {{"x", slice.pixel_m}, {"y", slice.pixel_m}}},
                        {"row_stride", slice.width * 4},
                        {"cell_stride", 4},
                        {"fields", {float_field("occupancy", 0)}}};
  return with_data(message, data);
}

std::string depth_grid(const mapping::MapSnapshot& snap, const mapping::KeyBox& known,
                       std::optional<double> depth_m, std::int64_t utc_ns, std::uint64_t max_cells,
                       const std::atomic<bool>* cancel) {
  mapping::SliceRequest req;
  req.axis = mapping::SliceAxis::z;
  req.max_cells = max_cells;
  req.cancel = cancel;
  const double res = snap.resolution();
  const double lo = known.lo.z * res, hi = (known.hi.z + 1) * res;
  req.position_m = std::clamp(depth_m.value_or(0.5 * (lo + hi)), lo, hi - 0.5 * res);
  const std::int64_t side =
      std::max<std::int64_t>(static_cast<std::int64_t>(known.hi.x) - known.lo.x,
                             static_cast<std::int64_t>(known.hi.y) - known.lo.y) +
      1;
  req.factor =
      static_cast<int>(std::clamp<std::int64_t>((side + kMaxGridSide - 1) / kMaxGridSide, 1, 1024));
  const auto slice = mapping::extract_slice(snap, req, known);
  if (!slice) return {};
  return grid(*slice, snap.params(), utc_ns);
}

json pose_scene(const PoseSample* pose, std::span<const BeamSample* const> beams,
                double beam_width_deg, std::int64_t utc_ns) {
  json entities = json::array();
  if (pose != nullptr) {
    const mapping::pose::RovState& s = pose->state;
    const auto q = orientation(s.heading_deg, s.pitch_deg, s.roll_deg);
    json rov = entity("rov", utc_ns);
    rov["cubes"].push_back({{"pose", pose_at(s.position, q)},
                            {"size", vec(0.4, 0.3, 0.25)},
                            {"color", rgba(1.0, 0.55, 0.1, 1.0)}});
    rov["arrows"].push_back({{"pose", pose_at(s.position, q)},
                             {"shaft_length", 0.6},
                             {"shaft_diameter", 0.05},
                             {"head_length", 0.25},
                             {"head_diameter", 0.15},
                             {"color", rgba(1.0, 0.85, 0.2, 1.0)}});
    const double d = 2.0 * s.sigma_m();
    rov["spheres"].push_back({{"pose", pose_at(s.position, {0, 0, 0, 1})},
                              {"size", vec(d, d, d)},
                              {"color", rgba(1.0, 0.55, 0.1, 0.15)}});
    rov["metadata"] = {{{"key", "sigma_m"}, {"value", std::to_string(s.sigma_m())}},
                       {{"key", "heading_deg"}, {"value", std::to_string(s.heading_deg)}}};
    entities.push_back(std::move(rov));
  }
  if (!beams.empty()) {
    // Each beam a thin wedge of its in-plane width; the newest brightest.
    json beam = entity("beam", utc_ns);
    json points = json::array();
    json colors = json::array();
    const double half = 0.5 * std::max(beam_width_deg, 0.5) * kDeg;
    for (std::size_t i = 0; i < beams.size(); ++i) {
      const BeamSample& b = *beams[i];
      const mapping::Vec3 d = b.direction;
      const mapping::Vec3 n = b.plane_normal;
      const mapping::Vec3 across{n.y * d.z - n.z * d.y, n.z * d.x - n.x * d.z,
                                 n.x * d.y - n.y * d.x};
      const double r = b.range_m;
      const auto at = [&](double sign) {
        return vec(b.origin.x + r * (d.x * std::cos(half) + sign * across.x * std::sin(half)),
                   b.origin.y + r * (d.y * std::cos(half) + sign * across.y * std::sin(half)),
                   b.origin.z + r * (d.z * std::cos(half) + sign * across.z * std::sin(half)));
      };
      const double alpha =
          0.15 + 0.6 * static_cast<double>(i + 1) / static_cast<double>(beams.size());
      for (const json& p : {vec(b.origin), at(-1.0), at(1.0)}) {
        points.push_back(p);
        colors.push_back(rgba(0.2, 0.9, 1.0, alpha));
      }
    }
    beam["triangles"].push_back({{"pose", identity_pose()},
                                 {"points", std::move(points)},
                                 {"color", rgba(0.2, 0.9, 1.0, 0.5)},
                                 {"colors", std::move(colors)},
                                 {"indices", json::array()}});
    const BeamSample& last = *beams.back();
    beam["lines"].push_back(
        {{"type", 2},
         {"pose", identity_pose()},
         {"thickness", 0.03},
         {"scale_invariant", false},
         {"points",
          {vec(last.origin), vec(last.origin.x + last.direction.x * last.range_m,
                                 last.origin.y + last.direction.y * last.range_m,
                                 last.origin.z + last.direction.z * last.range_m)}},
         {"color", rgba(0.6, 1.0, 1.0, 1.0)},
         {"colors", json::array()},
         {"indices", json::array()}});
    entities.push_back(std::move(beam));
  }
  return {{"deletions", json::array()}, {"entities", std::move(entities)}};
}

json track_scene(std::span<const mapping::Vec3> track, std::int64_t utc_ns) {
  json e = entity("track", utc_ns);
  json points = json::array();
  for (const mapping::Vec3& p : track) points.push_back(vec(p));
  e["lines"].push_back({{"type", 0},
                        {"pose", identity_pose()},
                        {"thickness", 0.05},
                        {"scale_invariant", false},
                        {"points", std::move(points)},
                        {"color", rgba(1.0, 0.9, 0.2, 1.0)},
                        {"colors", json::array()},
                        {"indices", json::array()}});
  return {{"deletions", json::array()}, {"entities", json::array({std::move(e)})}};
}

json location_fix(double lat_deg, double lon_deg, double alt_m, double sigma_h_m, double sigma_v_m,
                  bool approximated, std::int64_t utc_ns) {
  json covariance = json::array();
  const bool known = sigma_h_m >= 0 && sigma_v_m >= 0;
  for (int i = 0; i < 9; ++i) {
    double v = 0;
    if (known && (i == 0 || i == 4)) v = sigma_h_m * sigma_h_m;
    if (known && i == 8) v = sigma_v_m * sigma_v_m;
    covariance.push_back(v);
  }
  return {{"timestamp", timestamp(utc_ns)},
          {"frame_id", kFrame},
          {"latitude", lat_deg},
          {"longitude", lon_deg},
          {"altitude", alt_m},
          {"position_covariance", std::move(covariance)},
          {"position_covariance_type", known ? (approximated ? 1 : 2) : 0}};
}

}  // namespace cavemap::viewer::foxglove
