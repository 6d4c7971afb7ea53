// cavemap status: live status of a running daemon, as a table or as JSON.

#include <cstdio>
#include <memory>

#include <fmt/format.h>

#include "api_client.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

std::string age(const nlohmann::json& v) {
  if (!v.is_number()) return "-";
  return fmt::format("{:.1f} s", v.get<double>());
}

void print_table(const nlohmann::json& s) {
  std::printf("cavemapd %s, up %.1f s, state directory %s\n", s.value("release", "?").c_str(),
              s.value("uptime_s", 0.0), s.value("state_dir", "?").c_str());
  std::printf("%-7s %-14s %-12s %10s %8s %7s %8s %10s  %s\n", "device", "driver", "state",
              "bytes in", "frames", "errors", "reopens", "last frame", "message");
  for (const auto& d : s.value("devices", nlohmann::json::array())) {
    const auto errors = d.value("decode_errors", 0ULL) + d.value("bad_frames", 0ULL);
    std::printf(
        "%-7s %-14s %-12s %10llu %8llu %7llu %8llu %10s  %s\n", d.value("name", "?").c_str(),
        d.value("driver", "?").c_str(), d.value("state", "?").c_str(),
        static_cast<unsigned long long>(d.value("bytes_in", 0ULL)),
        static_cast<unsigned long long>(d.value("frames", 0ULL)),
        static_cast<unsigned long long>(errors),
        static_cast<unsigned long long>(d.value("reconnects", 0ULL)),
        age(d.value("last_frame_age_s", nlohmann::json())).c_str(), d.value("message", "").c_str());
  }
  if (const auto m = s.find("map"); m != s.end() && m->is_object()) {
    // The map's figures a survey team looks at; the rest of the section is in --json.
    const auto rays = m->value("rays", nlohmann::json::object());
    std::printf(
        "map: %s, %.2f m cells, version %llu, %llu bricks, %.2f M known cells, %.1f MiB; rays "
        "%llu integrated, %llu dropped; last save %s\n",
        m->value("state", "?").c_str(), m->value("resolution_m", 0.0),
        static_cast<unsigned long long>(m->value("version", 0ULL)),
        static_cast<unsigned long long>(m->value("bricks", 0ULL)),
        static_cast<double>(m->value("known_cells", 0ULL)) / 1e6,
        static_cast<double>(m->value("memory_bytes", 0ULL)) / (1024.0 * 1024.0),
        static_cast<unsigned long long>(rays.value("integrated", 0ULL)),
        static_cast<unsigned long long>(rays.value("dropped", 0ULL)),
        m->contains("last_save") && (*m)["last_save"].is_object()
            ? (*m)["last_save"].value("utc", "?").c_str()
            : "never");
  }
  if (const auto l = s.find("localise"); l != s.end() && l->is_object()) {
    // The corrected pose beside the raw one (the pose line below), with its spread.
    const auto rays = l->value("rays", nlohmann::json::object());
    const auto corr = l->value("correction", nlohmann::json::object());
    const auto spread = l->value("spread", nlohmann::json::object());
    std::printf(
        "localise: %s, %llu of %llu particles; correction %+.2f m east %+.2f m north %+.2f deg, "
        "spread %.2f m %.2f deg; rays %llu delivered, %llu waiting; %.1f ms a ray\n",
        l->value("state", "?").c_str(),
        static_cast<unsigned long long>(l->value("particles", 0ULL)),
        static_cast<unsigned long long>(l->value("configured_particles", 0ULL)),
        corr.value("x", 0.0), corr.value("y", 0.0), corr.value("heading_deg", 0.0),
        spread.value("horizontal_m", 0.0), spread.value("heading_deg", 0.0),
        static_cast<unsigned long long>(rays.value("delivered", 0ULL)),
        static_cast<unsigned long long>(rays.value("waiting", 0ULL)), l->value("ms_per_ray", 0.0));
  }
  for (const auto& [section, value] : s.items()) {
    if (section == "class" || section == "release" || section == "uptime_s" ||
        section == "state_dir" || section == "devices" || section == "map" ||
        section == "localise") {
      continue;
    }
    std::printf("%s: %s\n", section.c_str(), value.dump().c_str());
  }
}

}  // namespace

void add_status(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("status", "live status from a running cavemapd");
  auto endpoint = std::make_shared<ApiEndpoint>();
  auto json = std::make_shared<bool>(false);
  add_endpoint_options(*cmd, *endpoint);
  cmd->add_flag("--json", *json, "print the STATUS object as JSON");
  cmd->callback([&action, endpoint, json] {
    action = [endpoint, json] {
      ApiClient client(*endpoint);
      const nlohmann::json status = client.request({{"cmd", "status"}}, "STATUS");
      if (*json) {
        std::printf("%s\n", status.dump(2).c_str());
      } else {
        print_table(status);
      }
      return 0;
    };
  });
}

}  // namespace cavemap::tools
