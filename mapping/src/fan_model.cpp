#include "cavemap/mapping/fan_model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "cavemap/mapping/cell_walk.hpp"

namespace cavemap::mapping {
namespace {

constexpr int kPatternLevels = 16;
constexpr std::size_t kBrickSlots = 8192;  // open addressing; a ping touches a few hundred
constexpr double kInf = std::numeric_limits<double>::infinity();

// Two-way power pattern of a Gaussian beam, relative to the axis, at angle x from it: the one-way
// pattern is −3 dB at ±full_width/2.
double two_way(double x, double full_width) {
  const double r = 2.0 * x / full_width;
  return std::exp2(-2.0 * r * r);
}

std::size_t brick_hash(CellKey origin) {
  const auto ux = static_cast<std::uint32_t>(origin.x >> 3);
  const auto uy = static_cast<std::uint32_t>(origin.y >> 3);
  const auto uz = static_cast<std::uint32_t>(origin.z >> 3);
  const std::uint32_t h = ux * 73856093U ^ uy * 19349663U ^ uz * 83492791U;
  return h & (kBrickSlots - 1);
}

// Branch-free (CellKey's == compares axis by axis): a walk compares every cell's block with the
// last one, and which axis differs is irregular.
bool same_block(CellKey a, CellKey b) {
  return ((a.x ^ b.x) | (a.y ^ b.y) | (a.z ^ b.z)) == 0;
}

CellKey brick_origin(CellKey k) {
  return {k.x & ~7, k.y & ~7, k.z & ~7};
}

int brick_index(CellKey k) {
  return (k.x & 7) | ((k.y & 7) << 3) | ((k.z & 7) << 6);
}

// The lowest row of cells (key.z) whose centres lie above height z: (key.z + 0.5) · resolution
// > z exactly for the rows from it up, as the test reads cell by cell (rounding is monotonic, so
// the rows for which it holds are all those from one up). Beyond int32: none.
std::int64_t first_row_above(double z, double resolution) {
  const auto above = [&](std::int64_t row) {
    return (static_cast<double>(row) + 0.5) * resolution > z;
  };
  std::int64_t lo = std::numeric_limits<std::int32_t>::min();
  std::int64_t hi = std::int64_t{std::numeric_limits<std::int32_t>::max()} + 1;
  if (above(lo)) return lo;
  while (hi - lo > 1) {  // above(lo) is false, and hi is above (or past every row)
    const std::int64_t mid = lo + (hi - lo) / 2;
    (above(mid) ? hi : lo) = mid;
  }
  return hi;
}

}  // namespace

// The map's cells through the model's reader, a block at a time. A small value (the copy buffer
// lives elsewhere), so a walk can hold one in registers; copies share that buffer, so only one
// copy is read from at a time (the trace's, then plan's, which re-reads: it holds no block).
class FanModel::CellReader {
 public:
  CellReader(const void* map, Reader read, std::uint8_t* copy)
      : map_(map), read_(read), copy_(copy) {}
  std::uint8_t operator()(CellKey k) {
    const std::uint8_t* cells = block(brick_origin(k));
    return cells != nullptr ? cells[brick_index(k)] : kUnknownCell;
  }
  // The block of 8³ cells from `origin` (a multiple of 8 on every axis); nullptr: all unknown.
  const std::uint8_t* block(CellKey origin) {
    if (!(held_ && same_block(origin, origin_))) {
      cells_ = read_(map_, origin, copy_);
      origin_ = origin;
      held_ = true;
    }
    return cells_;
  }

 private:
  const void* map_;
  Reader read_;
  bool held_ = false;
  CellKey origin_;
  const std::uint8_t* cells_ = nullptr;
  std::uint8_t* copy_;
};

std::string validate(const FanParams& p) {
  if (!(p.in_plane_width_deg > 0.0 && p.in_plane_width_deg < 90.0)) {
    return fmt::format("fan in-plane width {} deg is not in (0, 90)", p.in_plane_width_deg);
  }
  if (!(p.out_of_plane_width_deg > 0.0 && p.out_of_plane_width_deg < 120.0)) {
    return fmt::format("fan out-of-plane width {} deg is not in (0, 120)",
                       p.out_of_plane_width_deg);
  }
  if (!(p.free_p > 0.0 && p.free_p <= 0.5)) {
    return fmt::format("fan free_p {} is not in (0, 0.5]", p.free_p);
  }
  if (!(p.return_p >= 0.5 && p.return_p < 1.0)) {
    return fmt::format("fan return_p {} is not in [0.5, 1)", p.return_p);
  }
  if (!(p.free_half_width_deg >= 0.0 && p.free_half_width_deg <= 0.5 * p.out_of_plane_width_deg)) {
    return fmt::format("fan free_half_width_deg {} is not in 0..half the out-of-plane width",
                       p.free_half_width_deg);
  }
  if (!(p.occupied_in_plane_half_deg > 0.0 &&
        p.occupied_in_plane_half_deg <= 0.5 * p.in_plane_width_deg)) {
    return fmt::format("fan occupied_in_plane_half_deg {} is not in (0, half the in-plane width]",
                       p.occupied_in_plane_half_deg);
  }
  if (!(p.strong_return_p >= p.return_p && p.strong_return_p < 1.0)) {
    return fmt::format("fan strong_return_p {} is not in [return_p, 1)", p.strong_return_p);
  }
  if (!(p.strong_return_counts >= 1.0 && p.strong_return_counts <= 255.0)) {
    return fmt::format("fan strong_return_counts {} is not in 1..255", p.strong_return_counts);
  }
  if (!(p.first_observation_p > 0.0 && p.first_observation_p < 1.0)) {
    return fmt::format("fan first_observation_p {} is not in (0, 1)", p.first_observation_p);
  }
  if (!(p.surface_margin_m >= 0.0 && p.surface_margin_m <= 10.0)) {
    return fmt::format("fan surface_margin_m {} is not in 0..10", p.surface_margin_m);
  }
  if (!(p.confident_p > 0.5 && p.confident_p <= 1.0)) {
    return fmt::format("fan confident_p {} is not in (0.5, 1]", p.confident_p);
  }
  if (!(p.prior_exponent >= 0.0 && p.prior_exponent <= 16.0)) {
    return fmt::format("fan prior_exponent {} is not in 0..16", p.prior_exponent);
  }
  if (!(p.arc_half_depth_m >= 0.0 && p.arc_half_depth_m <= 5.0)) {
    return fmt::format("fan arc_half_depth_m {} is not in 0..5", p.arc_half_depth_m);
  }
  if (!(p.arc_offset_m >= -1.0 && p.arc_offset_m <= 1.0)) {
    return fmt::format("fan arc_offset_m {} is not in -1..1", p.arc_offset_m);
  }
  if (!(p.unsupported_share >= 0.0 && p.unsupported_share <= 1.0)) {
    return fmt::format("fan unsupported_share {} is not in 0..1", p.unsupported_share);
  }
  if (!(p.support_depth_m >= 0.0 && p.support_depth_m <= 5.0)) {
    return fmt::format("fan support_depth_m {} is not in 0..5", p.support_depth_m);
  }
  if (p.free_margin_bins < 0 || p.free_margin_bins > 16) {
    return fmt::format("fan free_margin_bins {} is not in 0..16", p.free_margin_bins);
  }
  if (!(p.free_without_return_m >= 0.0 && std::isfinite(p.free_without_return_m))) {
    return fmt::format("fan free_without_return_m {} is not a distance", p.free_without_return_m);
  }
  if (!(p.second_return_weight >= 0.0 && p.second_return_weight <= 1.0)) {
    return fmt::format("fan second_return_weight {} is not in 0..1", p.second_return_weight);
  }
  if (!(p.first_before_second_weight >= 0.0 && p.first_before_second_weight <= 1.0)) {
    return fmt::format("fan first_before_second_weight {} is not in 0..1",
                       p.first_before_second_weight);
  }
  if (!(p.slope_max_incidence_deg >= 0.0 && p.slope_max_incidence_deg < 90.0)) {
    return fmt::format("fan slope_max_incidence_deg {} is not in [0, 90)",
                       p.slope_max_incidence_deg);
  }
  if (!(p.slope_max_gap_s >= 0.0 && p.slope_max_gap_s <= 60.0)) {
    return fmt::format("fan slope_max_gap_s {} is not in 0..60", p.slope_max_gap_s);
  }
  if (!(p.max_range_m >= 0.0 && std::isfinite(p.max_range_m))) {
    return fmt::format("fan max range {} m is not a distance", p.max_range_m);
  }
  return validate(p.detection);
}

FanModel::FanModel(FanParams params, LogOddsScale scale, double resolution_m)
    : params_(params),
      scale_(scale),
      resolution_(resolution_m),
      reader_(params.detection, wall_slope_params(params)) {
  if (const std::string why = validate(params_); !why.empty()) throw std::invalid_argument(why);
  if (!(resolution_m > 0.0 && std::isfinite(resolution_m))) {
    throw std::invalid_argument(fmt::format("resolution {} m is not positive", resolution_m));
  }
  const double free_steps = logit(params_.free_p) / scale_.step;
  for (int w = 0; w <= kPatternLevels; ++w) {
    free_delta_[w] =
        static_cast<int>(std::clamp(std::round(free_steps * w / kPatternLevels), -127.0, 127.0));
  }
  // The smallest cell value whose probability reaches confident_p.
  for (int v = 0; v <= 255; ++v) {
    if (scale_.probability(static_cast<std::uint8_t>(v)) >= params_.confident_p) {
      confident_value_ = static_cast<std::uint8_t>(v);
      break;
    }
  }
  if (params_.confident_p >= 1.0) confident_value_ = 255;
  prior_delta_ = static_cast<int>(
      std::clamp(std::round(logit(params_.first_observation_p) / scale_.step), -127.0, 127.0));
  brick_slots_.assign(kBrickSlots, -1);
}

struct FanModel::Geometry {
  Vec3 o, d, n, u;
  double r_near = 0.0;
  double r_free_end = 0.0;  // free space in [r_near, r_free_end)
  double r_arc0 = kInf;     // the return's arc in [r_arc0, r_arc1)
  double r_arc1 = kInf;
  double r_second0 = kInf;  // a second return's arc, beyond the first
  double r_second1 = kInf;
  double r_end = 0.0;  // where tracing stops
  double surface_z = kInf;
  double slope = 0.0;  // the first arc's range changes by slope * theta across the beam
  double free_along_slope = -kInf;  // free space at theta up to free_along_slope + slope * theta
};

FanModel::ScratchBrick& FanModel::scratch_for(CellKey k) {
  const CellKey origin = brick_origin(k);
  std::size_t slot = brick_hash(origin);
  while (true) {
    const std::int32_t at = brick_slots_[slot];
    if (at < 0) break;
    if (bricks_[static_cast<std::size_t>(at)].origin == origin) {
      return bricks_[static_cast<std::size_t>(at)];
    }
    slot = (slot + 1) & (kBrickSlots - 1);
  }
  brick_slots_[slot] = static_cast<std::int32_t>(bricks_.size());
  ScratchBrick& b = bricks_.emplace_back();
  b.origin = origin;
  std::memset(b.free_level, 0, sizeof b.free_level);
  std::memset(b.arc, 0, sizeof b.arc);
  b.touched_count = 0;
  return b;
}

void FanModel::clear_scratch() {
  for (const ScratchBrick& b : bricks_) {
    std::size_t slot = brick_hash(b.origin);
    while (brick_slots_[slot] >= 0) {
      brick_slots_[slot] = -1;
      slot = (slot + 1) & (kBrickSlots - 1);
    }
  }
  bricks_.clear();
  arc_.clear();
  second_arc_.clear();
}

std::uint32_t FanModel::trace(const Geometry& g, CellReader& reader) {
  // Locals, not references: the walks below store bytes (free levels), which the compiler must
  // assume may alias anything it would otherwise reload from memory after every cell.
  CellReader read = reader;
  const double half_a = 0.5 * params_.in_plane_width_deg * kRadPerDegree;
  const double half_b = 0.5 * params_.out_of_plane_width_deg * kRadPerDegree;
  const double wa = params_.in_plane_width_deg * kRadPerDegree;
  const double wb = params_.out_of_plane_width_deg * kRadPerDegree;
  // The finest directions are no more than 0.9 cells apart at the end of the trace: the arc and
  // the free space's far part use all of them; nearer octaves of range every 2nd, 4th, ...
  const double fine = 0.9 * resolution_ / g.r_end;
  const int na = std::max(1, static_cast<int>(std::ceil(2.0 * half_a / fine)));
  const int nb = std::max(1, static_cast<int>(std::ceil(2.0 * half_b / fine)));
  block_range_.assign(static_cast<std::size_t>(na) * static_cast<std::size_t>(nb), kInf);
  const double step_a = 2.0 * half_a / na, step_b = 2.0 * half_b / nb;
  const double occupied_half_a = params_.occupied_in_plane_half_deg * kRadPerDegree;
  const double free_half = params_.free_half_width_deg * kRadPerDegree;
  const bool mirror = params_.mirror_surface && std::isfinite(g.surface_z);
  const auto blocked_at = [&](int row, int col) -> double& {
    return block_range_[static_cast<std::size_t>(row) * static_cast<std::size_t>(na) +
                        static_cast<std::size_t>(col)];
  };
  const auto psi_of = [&](int row) { return -half_b + (row + 0.5) * step_b; };
  const auto theta_of = [&](int col) { return -half_a + (col + 0.5) * step_a; };
  const auto direction = [&](double theta, double psi) {
    return (g.d * std::cos(theta) + g.u * std::sin(theta)) * std::cos(psi) + g.n * std::sin(psi);
  };
  // The cells along a direction over path lengths [t0, t1): straight, or, where the path meets
  // the water surface, on along its mirror image. visit(key, t_in, t_out) until it says false;
  // cells of the turn that lie in the air are skipped.
  const std::int64_t air_row = first_row_above(g.surface_z, resolution_);
  const auto follow = [&](Vec3 dir, double t0, double t1, auto&& visit) {
    Vec3 start = g.o + dir * t0;
    if (mirror && start.z > g.surface_z) {
      start.z = 2.0 * g.surface_z - start.z;
      dir.z = -dir.z;
    }
    double leg_end = t1;
    if (mirror && dir.z > 0.0) leg_end = std::min(t1, t0 + (g.surface_z - start.z) / dir.z);
    const auto in_water = [&](CellKey key, double t_in, double t_out) {
      if (key.z >= air_row) return mirror;  // air: skipped, or the end
      return visit(key, t_in, t_out);
    };
    if (!walk_cells(start, dir, t0, leg_end, resolution_, in_water)) return;
    if (leg_end >= t1) return;
    Vec3 turn = start + dir * (leg_end - t0);
    turn.z = g.surface_z;
    walk_cells(turn, Vec3{dir.x, dir.y, -dir.z}, leg_end, t1, resolution_, in_water);
  };

  std::uint32_t sub_rays = 0;
  ScratchBrick* last = nullptr;
  const auto brick_of_cell = [&](CellKey k) -> ScratchBrick& {
    const CellKey origin = brick_origin(k);
    if (last == nullptr || !(last->origin == origin)) last = &scratch_for(k);
    return *last;
  };

  // Free space, and the search for walls the map already knows, up to the arc: octaves of range
  // from the head itself (the near field carries no evidence, but a known wall there still stops
  // the beam). Directions outside the free band only look for known walls, at a quarter of the
  // angular resolution.
  const double reach_axis = std::isfinite(g.r_second0) ? g.r_second0 : g.r_arc0;
  const double free_far = g.free_along_slope + std::abs(g.slope) * half_a;
  const double reach = std::min(g.r_end, std::max(reach_axis, free_far));
  // Octaves counted back from the far end, [reach/2, reach), [reach/4, reach/2), ...: an octave
  // traced every 2^k-th direction ends at reach/2^k, where those directions are as far apart as
  // the finest ones at the reach (0.9 cells), so no cell falls between two of them.
  const double start = std::min(resolution_, 0.5 * reach);
  std::vector<double> bounds{reach};
  while (bounds.back() * 0.5 > start) bounds.push_back(bounds.back() * 0.5);
  bounds.push_back(start);
  std::reverse(bounds.begin(), bounds.end());
  const int octaves = static_cast<int>(bounds.size()) - 1;
  constexpr int kLookStride = 4;
  const double r_near = g.r_near, r_free_end = g.r_free_end;
  const std::uint8_t confident_value = confident_value_;
  const auto is_free_row = [&](int row) { return std::abs(psi_of(row)) <= free_half; };
  for (int j = 0; j < octaves; ++j) {
    const double r0 = bounds[static_cast<std::size_t>(j)];
    const double r1 = bounds[static_cast<std::size_t>(j) + 1];
    const int octave_stride = 1 << std::min(octaves - 1 - j, 20);
    for (const bool free_rows : {true, false}) {
      const int stride = free_rows ? octave_stride : std::max(octave_stride, kLookStride);
      // A coarse ray stands for a block of stride × stride fine directions (clipped to the
      // beam): it runs through the block's middle, or, for a block the free band's edge cuts,
      // through the row of its own kind nearest the middle, so that every fine direction is
      // stood for by a ray of its kind.
      for (int lo_b = 0; lo_b < nb; lo_b += stride) {
        const int hi_b = std::min(nb, lo_b + stride);
        const int mid_b = (lo_b + hi_b - 1) / 2;
        int cb = -1;
        for (int off = 0; off < stride && cb < 0; ++off) {
          if (mid_b - off >= lo_b && is_free_row(mid_b - off) == free_rows) {
            cb = mid_b - off;
          } else if (mid_b + off < hi_b && is_free_row(mid_b + off) == free_rows) {
            cb = mid_b + off;
          }
        }
        if (cb < 0) continue;
        const double psi = psi_of(cb);
        const bool free_here = free_rows;
        const double pattern_b = two_way(psi, wb);
        for (int lo_a = 0; lo_a < na; lo_a += stride) {
          const int hi_a = std::min(na, lo_a + stride);
          const int ca = (lo_a + hi_a - 1) / 2;
          double& blocked = blocked_at(cb, ca);
          if (blocked <= r0) continue;
          const double theta = theta_of(ca);
          const double free_end = std::max(r_free_end, g.free_along_slope + g.slope * theta);
          const int level = std::clamp(
              static_cast<int>(std::lround(pattern_b * two_way(theta, wa) * kPatternLevels)), 1,
              kPatternLevels);
          ++sub_rays;
          // The block the walk is in, its map cells and its scratch (found at its first free
          // cell): one compare per cell while the walk stays in a block.
          CellKey held{std::numeric_limits<std::int32_t>::max(), 0, 0};  // no block's origin
          const std::uint8_t* cells = nullptr;
          ScratchBrick* scratch = nullptr;
          follow(direction(theta, psi), r0, r1, [&](CellKey key, double t_in, double t_out) {
            if (const CellKey origin = brick_origin(key); !same_block(origin, held)) {
              held = origin;
              cells = read.block(origin);
              scratch = nullptr;
            }
            const int index = brick_index(key);
            if ((cells != nullptr ? cells[index] : kUnknownCell) >= confident_value) {
              blocked = t_in;  // a wall the map is sure of: not carved, nothing behind it
              return false;
            }
            if (free_here && t_in >= r_near && t_out <= free_end) {
              if (scratch == nullptr) scratch = &brick_of_cell(key);
              scratch->touch(index, level);
            }
            return true;
          });
          if (blocked < kInf && stride > 1) {
            // The fine directions of its kind that the ray stands for are all blocked there.
            for (int y = lo_b; y < hi_b; ++y) {
              if (is_free_row(y) != free_rows) continue;
              for (int x = lo_a; x < hi_a; ++x) {
                blocked_at(y, x) = std::min(blocked_at(y, x), blocked);
              }
            }
          }
        }
      }
    }
  }

  // Whether the map holds the cell support_depth_m before an arc starting at r0, along `dir` (on
  // its mirror image above the surface), as water: a direction whose path ends in cells no ping
  // saw as water (under the floor, inside the rock) is an unlikely way for the echo to have come.
  const auto water_in_front = [&](Vec3 dir, double r0) {
    const double support_range = r0 - params_.support_depth_m;
    if (params_.unsupported_share >= 1.0 || !(support_range > 0.0)) return true;
    Vec3 q = g.o + dir * support_range;
    if (mirror && q.z > g.surface_z) q.z = 2.0 * g.surface_z - q.z;
    const double inv = 1.0 / resolution_;
    const CellKey key{static_cast<std::int32_t>(std::floor(q.x * inv)),
                      static_cast<std::int32_t>(std::floor(q.y * inv)),
                      static_cast<std::int32_t>(std::floor(q.z * inv))};
    return read(key) < kUnknownCell;
  };
  // An arc: every fine direction within the occupied in-plane band that reaches it.
  const auto arc_over = [&](double r0_axis, double r1_axis, double slope,
                            std::vector<ArcCell>& out) {
    if (!(r0_axis < g.r_end)) return;
    for (int cb = 0; cb < nb; ++cb) {
      const double psi = psi_of(cb);
      const double pattern_b = two_way(psi, wb);
      for (int ca = 0; ca < na; ++ca) {
        const double theta = theta_of(ca);
        const double r0 = r0_axis + slope * theta, r1 = r1_axis + slope * theta;
        if (std::abs(theta) > occupied_half_a || blocked_at(cb, ca) <= r0) continue;
        auto density = static_cast<float>(pattern_b * two_way(theta, wa));
        const Vec3 dir = direction(theta, psi);
        if (!water_in_front(dir, r0)) density *= static_cast<float>(params_.unsupported_share);
        follow(dir, r0, r1, [&](CellKey key, double, double) {
          const bool confident = read(key) >= confident_value_;
          // A wall the map is sure of is the return's likeliest reflector, and nothing lies
          // behind it; the water surface itself is not a wall.
          if (confident || (key.z + 0.5) * resolution_ <= g.surface_z - params_.surface_margin_m) {
            out.push_back({key, density, static_cast<float>(psi)});
          }
          return !confident;
        });
      }
    }
  };
  arc_over(g.r_arc0, g.r_arc1, g.slope, arc_);
  arc_over(g.r_second0, g.r_second1, 0.0, second_arc_);
  return sub_rays;
}

void FanModel::share_arc(std::vector<ArcCell>& arc, const EchoReturn& echo, double weight,
                         CellReader& cells, FanPingStats& st) {
  // Merge the arc's samples per cell, then share one reflector among the cells.
  std::sort(arc.begin(), arc.end(),
            [](const ArcCell& a, const ArcCell& b) { return a.key < b.key; });
  std::size_t out = 0;
  for (std::size_t i = 0; i < arc.size(); ++i) {
    if (out > 0 && arc[out - 1].key == arc[i].key) {
      ArcCell& c = arc[out - 1];
      const float d = c.density + arc[i].density;
      c.psi = (c.psi * c.density + arc[i].psi * arc[i].density) / d;
      c.density = d;
    } else {
      arc[out++] = arc[i];
    }
  }
  arc.resize(out);
  // Each cell's share: the beam pattern that fell into it times what the map believes of it,
  // relative to the likeliest cell of the arc.
  double largest = 0.0;
  std::vector<double>& mass = share_scratch_;
  mass.resize(arc.size());
  for (std::size_t i = 0; i < arc.size(); ++i) {
    const double p = scale_.probability(cells(arc[i].key));
    mass[i] = static_cast<double>(arc[i].density) * std::pow(p, params_.prior_exponent);
    largest = std::max(largest, mass[i]);
  }
  // A stronger return is likelier a wall: its odds rise from return_p at the detection floor to
  // strong_return_p at strong_return_counts; `weight` scales how much the odds move.
  const double lo = params_.detection.min_threshold, hi = params_.strong_return_counts;
  const double f = std::clamp((echo.peak - lo) / std::max(hi - lo, 1.0), 0.0, 1.0);
  const double p_return = params_.return_p + f * (params_.strong_return_p - params_.return_p);
  const double lambda_minus_1 = weight * (p_return / (1.0 - p_return) - 1.0);
  for (std::size_t i = 0; i < arc.size(); ++i) {
    const double w = largest > 0.0 ? mass[i] / largest : 0.0;
    const double steps = std::log1p(lambda_minus_1 * w) / scale_.step;
    arc[i].delta = static_cast<int>(std::clamp(std::round(steps), 0.0, 127.0));
    if (arc[i].delta > 0) {
      ++st.occupied_cells;
      scratch_for(arc[i].key).arc[brick_index(arc[i].key)] = true;
    }
  }
}

bool FanModel::plan(const PlacedRay& ray, const void* map, Reader read, FanPingStats& st) {
  clear_scratch();
  if (ray.intensities.empty() || !(ray.bin_length_m > 0.0 && std::isfinite(ray.bin_length_m)))
    return false;
  if (!has_finite_geometry(ray)) return false;
  const double max_range = ray.bin_length_m * static_cast<double>(ray.intensities.size());
  if (max_range > 1000.0 || norm(ray.origin) > 1e6) return false;

  const PingReading reading = ray.reading ? *ray.reading : reader_.read(ray);
  last_slope_ = 0.0;
  if (reading.learning || reading.blocked_in_near_field) return false;

  Geometry g;
  g.o = ray.origin;
  g.d = normalized(ray.direction);
  Vec3 n = ray.plane_normal - g.d * dot(ray.plane_normal, g.d);
  if (norm(n) < 1e-6) return false;
  g.n = normalized(n);
  g.u = cross(g.n, g.d);
  const double bin = ray.bin_length_m;
  const double end =
      params_.max_range_m > 0.0 ? std::min(max_range, params_.max_range_m) : max_range;
  g.r_near = reading.near_field_bins * bin;
  if (reading.first) {
    const EchoReturn& r = *reading.first;
    const double half = std::max(params_.arc_half_depth_m, 0.5 * bin);
    const double centre = r.centroid_bin * bin + params_.arc_offset_m;
    g.r_arc0 = centre - half;
    g.r_arc1 = centre + half;
    g.r_free_end = std::max(g.r_near, (r.first_bin - params_.free_margin_bins) * bin);
    g.slope = usable_wall_slope(reading.wall_slope, r.centroid_bin * bin,
                                params_.slope_max_incidence_deg);
    last_slope_ = g.slope;
    const double shift = std::abs(g.slope) * params_.occupied_in_plane_half_deg * kRadPerDegree;
    if (g.slope != 0.0 && params_.free_along_slope) {
      g.free_along_slope = g.r_arc0 - params_.free_margin_bins * bin;
    }
    g.r_end = std::min(g.r_arc1 + shift, end);
    if (reading.second && params_.second_return_weight > 0.0) {
      const double c2 = reading.second->centroid_bin * bin + params_.arc_offset_m;
      g.r_second0 = c2 - half;
      g.r_second1 = c2 + half;
      if (g.r_second0 < end) {
        g.r_end = std::min(g.r_second1, end);
      } else {
        g.r_second0 = g.r_second1 = kInf;
      }
    }
    st.has_return = g.r_arc0 < end;
    if (!st.has_return) {
      g.r_arc0 = g.r_arc1 = kInf;
      g.r_free_end = std::min(g.r_free_end, end);
    }
  } else {
    g.r_free_end = std::min(end, params_.free_without_return_m);
    g.r_end = g.r_free_end;
  }
  if (std::isfinite(ray.water_surface_z)) g.surface_z = ray.water_surface_z;
  if (!(g.r_end > g.r_near)) return false;
  st.used = true;
  CellReader cells(map, read, read_copy_.data());
  st.sub_rays = trace(g, cells);

  const double first_weight = second_arc_.empty() ? 1.0 : params_.first_before_second_weight;
  if (!arc_.empty()) share_arc(arc_, *reading.first, first_weight, cells, st);
  if (!second_arc_.empty()) {
    share_arc(second_arc_, *reading.second, params_.second_return_weight, cells, st);
    arc_.insert(arc_.end(), second_arc_.begin(), second_arc_.end());
  }
  for (const ScratchBrick& b : bricks_) {
    for (int j = 0; j < b.touched_count; ++j) st.free_cells += b.arc[b.touched[j]] ? 0U : 1U;
  }
  return true;
}

}  // namespace cavemap::mapping
