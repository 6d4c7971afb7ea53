// cavemap-bench [--tiny|--quick] [--json] [--only NAME]: runs the registered benchmarks and
// prints a table per benchmark (or one JSON object), with the machine they ran on.

#include <sys/utsname.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "bench.hpp"

namespace cavemap::bench {

std::vector<Entry>& registry() {
  static std::vector<Entry> entries;
  return entries;
}

Registration::Registration(const char* name, BenchFn fn) {
  registry().push_back({name, fn});
}

void Context::row(std::string name, double value, std::string unit, std::string note) {
  rows_.push_back({{"name", std::move(name)},
                   {"value", value},
                   {"unit", std::move(unit)},
                   {"note", std::move(note)}});
}

void Context::metric(const std::string& key, double value) {
  metrics_[key] = value;
}

void Context::note(std::string text) {
  notes_.push_back(std::move(text));
}

double seconds(const std::function<void()>& fn) {
  const auto t0 = std::chrono::steady_clock::now();
  fn();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

namespace {

nlohmann::json machine() {
  std::string cpu = "unknown";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGE_SIZE);
  utsname u{};
  ::uname(&u);
  return {{"cpu", cpu},
          {"cores", std::thread::hardware_concurrency()},
          {"memory_gib", static_cast<double>(pages) * static_cast<double>(page) / (1 << 30)},
          {"kernel", std::string(u.release)},
          {"compiler", __VERSION__}};
}

}  // namespace
}  // namespace cavemap::bench

int main(int argc, char** argv) {
  using namespace cavemap::bench;
  CLI::App cli{"cavemap-bench: cavemap's benchmarks, each against a baseline run alongside"};
  bool tiny = false, quick = false, json = false;
  std::vector<std::string> only;
  cli.add_flag("--tiny", tiny, "smallest inputs (CI: builds and runs, figures meaningless)");
  cli.add_flag("--quick", quick, "under a minute in total");
  cli.add_flag("--json", json, "one JSON object instead of tables");
  cli.add_option("--only", only, "run only these benchmarks");
  CLI11_PARSE(cli, argc, argv);
  const Size size = tiny ? Size::tiny : quick ? Size::quick : Size::full;

  nlohmann::json out = {{"machine", machine()},
                        {"size", tiny    ? "tiny"
                                 : quick ? "quick"
                                         : "full"},
                        {"benchmarks", nlohmann::json::object()}};
  for (const Entry& e : registry()) {
    if (!only.empty() && std::find(only.begin(), only.end(), e.name) == only.end()) continue;
    Context ctx(size);
    const double took = seconds([&] { e.fn(ctx); });
    out["benchmarks"][e.name] = {{"rows", ctx.rows()}, {"notes", ctx.notes()}, {"seconds", took}};
    for (const auto& [k, v] : ctx.metrics().items()) out[k] = v;
    if (!json) {
      std::printf("\n== %s (%.1f s)\n", e.name, took);
      for (const auto& r : ctx.rows()) {
        std::printf("  %-48s %14.4g %-10s %s\n", r["name"].get<std::string>().c_str(),
                    r["value"].get<double>(), r["unit"].get<std::string>().c_str(),
                    r["note"].get<std::string>().c_str());
      }
      for (const auto& n : ctx.notes()) std::printf("  note: %s\n", n.c_str());
    }
  }
  if (json) {
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    std::printf("\nmachine: %s\n", out["machine"].dump().c_str());
  }
  return 0;
}
