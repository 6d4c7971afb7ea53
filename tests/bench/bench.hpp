#pragma once
// cavemap-bench: every benchmark registers itself here and reports rows of figures. A figure
// that compares with a baseline is measured in the same run, and its ratio is reported too.
//
//   CAVEMAP_BENCH(seanet_decode) {
//     ctx.row("framing+decoding", mb_per_s, "MB/s", "recorded head data, one core");
//     ctx.metric("seanet_decode_mb_per_s", mb_per_s);   // top-level key in --json
//   }

#include <algorithm>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace cavemap::bench {

enum class Size {
  tiny,   // CI: proves it builds and runs; seconds in total, figures meaningless
  quick,  // under a minute for everything
  full,   // the figures for docs/benchmarks.md
};

class Context {
 public:
  explicit Context(Size size) : size_(size) {}
  [[nodiscard]] Size size() const { return size_; }
  // Picks a problem size: tiny / quick / full.
  template <class T>
  [[nodiscard]] T pick(T tiny, T quick, T full) const {
    return size_ == Size::tiny ? tiny : size_ == Size::quick ? quick : full;
  }
  void row(std::string name, double value, std::string unit, std::string note = {});
  void metric(const std::string& key, double value);
  // For what a benchmark could not do ("array: out of memory at 100 maps"), said plainly.
  void note(std::string text);

  [[nodiscard]] const nlohmann::json& rows() const { return rows_; }
  [[nodiscard]] const nlohmann::json& metrics() const { return metrics_; }
  [[nodiscard]] const std::vector<std::string>& notes() const { return notes_; }

 private:
  Size size_;
  nlohmann::json rows_ = nlohmann::json::array();
  nlohmann::json metrics_ = nlohmann::json::object();
  std::vector<std::string> notes_;
};

using BenchFn = void (*)(Context&);

struct Registration {
  Registration(const char* name, BenchFn fn);
};

struct Entry {
  const char* name;
  BenchFn fn;
};
std::vector<Entry>& registry();

// Wall-clock seconds of fn() (steady clock).
double seconds(const std::function<void()>& fn);

// The q-quantile (0..1) of the samples: the one at rank floor(q n) in sorted order, the largest
// for q = 1, 0 when there are none.
inline double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0
                   : v[std::min(v.size() - 1,
                                static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace cavemap::bench

#define CAVEMAP_BENCH(name)                                                                    \
  static void cavemap_bench_##name(::cavemap::bench::Context& ctx);                            \
  static const ::cavemap::bench::Registration cavemap_bench_reg_##name(#name,                  \
                                                                       &cavemap_bench_##name); \
  static void cavemap_bench_##name(::cavemap::bench::Context& ctx)
