#include "cavemap/sim/world/echo_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "angles.hpp"
#include "cavemap/sim/world/random.hpp"

namespace cavemap::sim::world {
namespace {

constexpr double kCountsPerDb =
    255.0 / 80.0;  // 8-bit data: 0..255 = 0..80 dB (docs/protocols/seanet.md §8)
// A sub-ray's range spread is capped: past ~84 degrees of incidence tan() runs away, and a
// return smeared over metres is already lost in the noise.
constexpr double kMaxTanIncidence = 10.0;
constexpr double kMaxSpreadM = 3.0;
// The fast tracer's over-relaxation (CastOptions::relaxation): of 1.15, 1.3, 1.5 and 1.7, 1.3
// took the fewest distance evaluations in both worlds (docs/worlds.md); above it, more steps
// overshoot and are taken back.
constexpr double kRelaxation = 1.3;

double db_to_power(double db) {
  // 10^(db/10), as an exponential: libm's pow was a tenth of a cave ping's time.
  constexpr double kLn10Over10 = 0.23025850929940458;
  return std::exp(db * kLn10Over10);
}

// One-way power pattern of a Gaussian beam, -3 dB at +-full_width/2.
double one_way(double angle, double full_width) {
  const double x = 2.0 * angle / full_width;
  return std::exp2(-x * x);
}

double smoothstep01(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

// Steps bundles of nearly parallel rays from a common origin together (the sub-rays of one
// out-of-plane angle lie within a few degrees of each other). At parameter t every ray of a
// bundle is within t * spread of its axis point a(t), and the ball of radius r =
// trace_distance(a(t)) holds no surface, so each ray may step r - t * spread and still stay in
// that ball: one distance evaluation moves them all. A bundle stops when that step falls below
// half of r (near a wall the rays part ways), and each ray goes on alone from where it is.
// Writes each ray's start; returns the distance evaluations made.
int bundle_starts(const World& world, Vec3 origin, const std::vector<Vec3>& dirs, double max_range,
                  std::vector<double>& start, std::size_t bundle) {
  int steps = 0;
  // The transducer's own clearance is every ray's first step.
  const double r0 = std::max(world.trace_distance(origin), 0.0);
  ++steps;
  for (std::size_t first = 0; first < dirs.size(); first += bundle) {
    const std::size_t end = std::min(dirs.size(), first + bundle);
    Vec3 axis{0.0, 0.0, 0.0};
    for (std::size_t k = first; k < end; ++k) axis = axis + dirs[k];
    axis = mapping::normalized(axis);
    double spread = 0.0;  // the largest |dir - axis|: rays part from the axis by t times it
    for (std::size_t k = first; k < end; ++k) {
      spread = std::max(spread, mapping::norm(dirs[k] - axis));
    }
    double t = r0;
    while (t <= max_range) {
      const double r = world.trace_distance(origin + axis * t);
      ++steps;
      const double step = r - t * spread;
      if (!(step >= 0.5 * r) || r <= 0.0) break;
      t += step;
    }
    for (std::size_t k = first; k < end; ++k) start[k] = t;
  }
  return steps;
}

}  // namespace

Beam beam_of(const mapping::PlacedRay& ray) {
  return {ray.origin, ray.direction, ray.plane_normal};
}

std::array<MaterialEcho, kMaterialCount> default_materials() {
  std::array<MaterialEcho, kMaterialCount> m{};
  // Glazed tile: some diffuse scatter (the grout lines), a bright glint square on, and a fair
  // mirror: the glint of a wall met square on by the mirror path is the pool's echo wall.
  m[static_cast<std::size_t>(Material::tile)] = {-5.0, 1.0, 3.0, 4.0, 0.5};
  // Rock: the reference, diffuse. Rubble: rougher, more facets face the head.
  m[static_cast<std::size_t>(Material::rock)] = {0.0, 1.5, -200.0, 3.0, 0.0};
  m[static_cast<std::size_t>(Material::rubble)] = {1.0, 1.0, -200.0, 3.0, 0.0};
  m[static_cast<std::size_t>(Material::sand)] = {-8.0, 2.0, -200.0, 3.0, 0.0};
  // Water-air: a near-perfect mirror when calm (the pool), a blurred, weaker one with swell.
  m[static_cast<std::size_t>(Material::water_surface_calm)] = {-30.0, 2.0, 10.0, 2.0, 0.95};
  m[static_cast<std::size_t>(Material::water_surface_rough)] = {-20.0, 1.0, 0.0, 8.0, 0.3};
  return m;
}

EchoModel::EchoModel(EchoOptions options) : options_(options) {
  const int na = std::max(options_.in_plane_rays, 1);
  const int nb = std::max(options_.out_of_plane_rays, 1);
  // The fan spans +-one full width each way (two-way -24 dB at its edge).
  const double wa = options_.in_plane_width_deg * kDeg;
  const double wb = options_.out_of_plane_width_deg * kDeg;
  step_a_ = 2.0 * wa / na;
  step_b_ = 2.0 * wb / nb;
  for (int j = 0; j < nb; ++j) {
    for (int i = 0; i < na; ++i) {
      grid_.push_back(
          {na == 1 ? 0.0 : -wa + (i + 0.5) * step_a_, nb == 1 ? 0.0 : -wb + (j + 0.5) * step_b_});
    }
  }
  if (na == 1) step_a_ = wa;
  if (nb == 1) step_b_ = wb;
}

double EchoModel::backscatter(Material m, double incidence_rad) const {
  const MaterialEcho& e = options_.materials[static_cast<std::size_t>(m)];
  const double c = std::max(std::cos(incidence_rad), 0.0);
  const double lobe = e.specular_lobe_deg * kDeg;
  const double x = incidence_rad / lobe;
  return db_to_power(e.diffuse_db) * std::pow(c, e.lambert_exponent) +
         db_to_power(e.specular_db) * std::exp(-x * x);
}

double EchoModel::background_db(double range_m) const {
  return options_.background_db +
         options_.far_noise_rise_db *
             smoothstep01((range_m - options_.far_noise_start_m) / options_.far_noise_span_m);
}

double EchoModel::near_field_db(double range_m) const {
  return options_.near_field_db -
         10.0 * std::log10(std::exp(1.0)) * range_m / options_.near_field_decay_m;
}

void EchoModel::render(const World& world, const Beam& beam, const PingSpec& spec,
                       std::span<std::uint8_t> out, EchoStats* stats) const {
  const EchoOptions& o = options_;
  const std::size_t bins = out.size();
  if (bins == 0) return;
  const double bin = spec.bin_length_m > 0.0 ? spec.bin_length_m : 1e-3;
  const double max_range = static_cast<double>(bins) * bin;
  std::vector<double> power(bins, 0.0);

  // The beam's frame: axis, in-plane lateral, out-of-plane (made orthonormal).
  const Vec3 d0 = mapping::normalized(beam.direction);
  Vec3 n0 = beam.plane_normal - d0 * mapping::dot(beam.plane_normal, d0);
  n0 = mapping::normalized(n0);
  if (mapping::norm(n0) == 0.0) {  // no usable normal: any perpendicular will do
    n0 = mapping::normalized(
        mapping::cross(d0, std::abs(d0.z) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0}));
  }
  const Vec3 lat0 = mapping::cross(n0, d0);

  const double pulse = std::max(o.pulse_length_m, bin);
  const double spread_step = std::max(step_a_, step_b_);
  const auto deposit = [&](double range, double amplitude, double tan_incidence) {
    const double spread =
        std::min(range * spread_step * std::min(tan_incidence, kMaxTanIncidence), kMaxSpreadM);
    const double hw = std::sqrt(pulse * pulse + 0.25 * spread * spread);
    const double scale = amplitude * pulse / hw;  // the kernel's area stays the pulse's
    const auto first = static_cast<long>(std::floor((range - hw) / bin));
    const auto last = static_cast<long>(std::ceil((range + hw) / bin));
    for (long i = std::max(first, 0L); i <= std::min(last, static_cast<long>(bins) - 1); ++i) {
      const double x = ((static_cast<double>(i) + 0.5) * bin - range) / hw;
      if (std::abs(x) < 1.0) {
        power[static_cast<std::size_t>(i)] += scale * 0.5 * (1.0 + std::cos(kPi * x));
      }
    }
  };
  const auto loss = [&](double range) { return db_to_power(-o.loss_db_per_m * range); };

  const std::uint64_t ping_key = hash_combine(stream_key(o.seed, Stream::ping), spec.ping_id);
  const std::uint64_t jitter_key = hash_combine(stream_key(o.seed, Stream::subray), spec.ping_id);
  const double wa = o.in_plane_width_deg * kDeg, wb = o.out_of_plane_width_deg * kDeg;
  const bool jitter_a = o.in_plane_rays > 1, jitter_b = o.out_of_plane_rays > 1;

  // Weights first, to normalise them.
  std::vector<double> weight(grid_.size());
  std::vector<SubRay> rays(grid_.size());
  double total = 0.0;
  for (std::size_t k = 0; k < grid_.size(); ++k) {
    const std::uint64_t h = hash_combine(jitter_key, k);
    SubRay r = grid_[k];
    if (jitter_a) r.a += (unit01(h) - 0.5) * step_a_;
    if (jitter_b) r.b += (unit01(mix64(h)) - 0.5) * step_b_;
    const double pa = one_way(r.a, wa), pb = one_way(r.b, wb);
    weight[k] = pa * pa * pb * pb;  // two-way
    rays[k] = r;
    total += weight[k];
  }

  EchoStats st;
  std::vector<Vec3> dirs(rays.size());
  for (std::size_t k = 0; k < rays.size(); ++k) {
    const double ca = std::cos(rays[k].a), sa = std::sin(rays[k].a);
    const double cb = std::cos(rays[k].b), sb = std::sin(rays[k].b);
    dirs[k] = mapping::normalized((d0 * ca + lat0 * sa) * cb + n0 * sb);
  }
  // The fast tracer also over-relaxes its steps (the same hits, fewer distance evaluations).
  CastOptions trace;
  trace.relaxation = kRelaxation;
  // Where each sub-ray's own trace starts: 0 from the transducer, or how far its bundle took it.
  std::vector<double> start(rays.size(), 0.0);
  bool in_water = true;
  if (o.bundled_tracing) {
    in_water = world.water_distance(beam.origin) > 0.0;  // cast()'s own check, once
    // A bundle: the in-plane sub-rays of one out-of-plane angle (consecutive in grid_).
    const auto bundle = static_cast<std::size_t>(std::max(o.in_plane_rays, 1));
    if (in_water) {
      st.trace_steps += bundle_starts(world, beam.origin, dirs, max_range, start, bundle);
    }
  }

  for (std::size_t k = 0; k < rays.size(); ++k) {
    const double w = weight[k] / total;
    const Vec3 dir = dirs[k];
    ++st.rays;
    std::optional<Hit> hit;
    if (!o.bundled_tracing) {
      hit = world.cast(beam.origin, dir, max_range);
      st.trace_steps += World::last_cast_steps();
    } else if (in_water && start[k] <= max_range) {
      hit = world.cast_from(beam.origin, dir, start[k], max_range, trace);
      st.trace_steps += World::last_cast_steps();
    }
    if (!hit) continue;
    ++st.hits;
    const double cos_i = std::clamp(-mapping::dot(dir, hit->normal), 0.0, 1.0);
    const double incidence = std::acos(cos_i);
    const double tan_i = cos_i > 0.0 ? std::sqrt(1.0 - cos_i * cos_i) / cos_i : kMaxTanIncidence;
    deposit(hit->range_m, w * backscatter(hit->material, incidence) * loss(hit->range_m), tan_i);

    const double mirror = o.materials[static_cast<std::size_t>(hit->material)].mirror_reflectance;
    if (!o.multipath || mirror <= 0.0 || w * mirror * mirror < o.ghost_min_weight) continue;
    const Vec3 bounce = dir - hit->normal * (2.0 * mapping::dot(dir, hit->normal));
    const double left = max_range - hit->range_m;
    if (left <= 0.0) continue;
    ++st.ghost_rays;
    // Start just off the mirror, or the tracer would find it again at once.
    const std::optional<Hit> far = world.cast(hit->point + hit->normal * 0.01, bounce, left,
                                              o.bundled_tracing ? trace : CastOptions{});
    st.trace_steps += World::last_cast_steps();
    if (!far) continue;
    ++st.ghosts;
    const double cos2 = std::clamp(-mapping::dot(bounce, far->normal), 0.0, 1.0);
    const double tan2 = cos2 > 0.0 ? std::sqrt(1.0 - cos2 * cos2) / cos2 : kMaxTanIncidence;
    const double range = hit->range_m + 0.01 + far->range_m;
    deposit(range, w * mirror * mirror * backscatter(far->material, std::acos(cos2)) * loss(range),
            tan2);
  }

  const double source = db_to_power(o.source_db);
  const double level = std::max(o.noise_level, 0.0);
  const double speckle = std::min(level, 1.0);
  for (std::size_t i = 0; i < bins; ++i) {
    const double r = (static_cast<double>(i) + 0.5) * bin;
    double p = power[i] * source;
    if (level > 0.0) {
      const std::uint64_t h = hash_combine(ping_key, i);
      if (p > 0.0) p *= (1.0 - speckle) + speckle * exponential1(h);
      const double near_db =
          near_field_db(r) + o.near_field_spread_db * normal01(mix64(h ^ 0x2ULL));
      p += level *
           (db_to_power(background_db(r)) * exponential1(mix64(h ^ 0x1ULL)) + db_to_power(near_db));
    }
    const double counts = p > 1.0 ? 10.0 * std::log10(p) * kCountsPerDb : 0.0;
    out[i] = static_cast<std::uint8_t>(std::clamp(std::lround(counts), 0L, 255L));
  }
  if (stats != nullptr) *stats = st;
}

mapping::PlacedRay EchoModel::ping(const World& world, const Beam& beam, const PingSpec& spec,
                                   std::int64_t time_ns) const {
  mapping::PlacedRay ray;
  ray.time_ns = time_ns;
  ray.origin = beam.origin;
  ray.direction = mapping::normalized(beam.direction);
  ray.plane_normal = mapping::normalized(beam.plane_normal);
  ray.bin_length_m = spec.bin_length_m;
  ray.intensities.resize(spec.bins);
  render(world, beam, spec, ray.intensities, nullptr);
  return ray;
}

}  // namespace cavemap::sim::world
