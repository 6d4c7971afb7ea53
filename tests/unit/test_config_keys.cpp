// The configuration's key tables against what users read: docs/config.md must list exactly the
// tables' keys with the tables' defaults, and systemd/cavemapd.sample.json must show every key
// with its default (docs/config.md, "How the keys are checked").

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/daemon/config.hpp"
#include "cavemap/protocol/common/config_keys.hpp"
#include "test_support.hpp"

using namespace cavemap;
using protocol::KeyDefault;
using protocol::KeyDefaults;

namespace {

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string trim(std::string s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

// Numbers compare as numbers (the docs write 20 for 20.0, the tables hold 0.9 as 16 steps).
bool same_value(const nlohmann::json& a, const nlohmann::json& b) {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>();
    const double y = b.get<double>();
    return std::abs(x - y) <= 1e-9 * std::max({1.0, std::abs(x), std::abs(y)});
  }
  if (a.is_array() && b.is_array()) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!same_value(a[i], b[i])) return false;
    }
    return true;
  }
  if (a.is_object() && b.is_object()) {
    if (a.size() != b.size()) return false;
    for (const auto& [k, v] : a.items()) {
      if (!b.contains(k) || !same_value(v, b.at(k))) return false;
    }
    return true;
  }
  return a == b;
}

std::map<std::string, KeyDefault> by_path(const KeyDefaults& keys) {
  std::map<std::string, KeyDefault> out;
  for (const KeyDefault& k : keys) {
    EXPECT_TRUE(out.emplace(k.path, k).second) << k.path << " is in the tables twice";
  }
  return out;
}

// Splits "a, b, c" at the commas outside brackets and quotes.
std::vector<std::string> split_top_level(const std::string& text) {
  std::vector<std::string> parts;
  std::string cur;
  int depth = 0;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"') quoted = !quoted;
    if (!quoted && (c == '[' || c == '{')) ++depth;
    if (!quoted && (c == ']' || c == '}')) --depth;
    if (!quoted && depth == 0 && c == ',' && i + 1 < text.size() && text[i + 1] == ' ') {
      parts.push_back(trim(cur));
      cur.clear();
      ++i;
      continue;
    }
    cur += c;
  }
  parts.push_back(trim(cur));
  return parts;
}

// A default cell as a value: `"info"` -> "info", 20 -> 20, [] -> []; nullopt for prose.
std::optional<nlohmann::json> cell_value(std::string cell) {
  if (cell.size() >= 2 && cell.front() == '`' && cell.back() == '`' &&
      cell.find('`', 1) == cell.size() - 1) {
    cell = cell.substr(1, cell.size() - 2);
  }
  nlohmann::json j = nlohmann::json::parse(cell, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return std::nullopt;
  return j;
}

struct DocRow {
  int line;
  std::string path;
  std::string cell;  // the default as written
};

// Every row of every key table in docs/config.md. A table is preceded by a marker line
// `<!-- keys: PREFIX... -->` that says whose keys it lists ("api.http", "devices.<role>",
// "drivers.seanet"; nothing for the top level; several for keys that drivers share).
std::vector<DocRow> doc_rows(const std::string& text, std::vector<std::string>& problems) {
  std::vector<DocRow> rows;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  std::optional<std::vector<std::string>> prefixes;  // the marker's, until its table ends
  bool in_table = false;
  constexpr std::string_view kMarker = "<!-- keys:";
  while (std::getline(in, line)) {
    ++n;
    if (line.rfind(kMarker, 0) == 0) {
      const auto end = line.find("-->");
      std::istringstream words(line.substr(kMarker.size(), end - kMarker.size()));
      prefixes.emplace();
      for (std::string w; words >> w;) prefixes->push_back(w);
      if (prefixes->empty()) prefixes->push_back("");
      continue;
    }
    if (line.rfind("| key |", 0) == 0) {
      if (!prefixes) problems.push_back(fmt::format("line {}: a key table without a marker", n));
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (line.rfind("|---", 0) == 0) continue;
    if (line.rfind("|", 0) != 0) {
      in_table = false;
      prefixes.reset();
      continue;
    }
    if (!prefixes) continue;
    std::vector<std::string> cells;
    std::string cell;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '|') {
        cells.push_back(trim(cell));
        cell.clear();
      } else {
        cell += line[i];
      }
    }
    if (cells.size() < 3) {
      problems.push_back(fmt::format("line {}: a row without three cells", n));
      continue;
    }
    // The key cell: `a` or `a`, `b` or `latency.gps_ms`, `.tether_ms` (the same parent).
    std::vector<std::string> keys;
    for (std::size_t at = cells[0].find('`'); at != std::string::npos;) {
      const auto close = cells[0].find('`', at + 1);
      std::string k = cells[0].substr(at + 1, close - at - 1);
      if (!k.empty() && k.front() == '.' && !keys.empty()) {
        const auto dot = keys.back().rfind('.');
        k = (dot == std::string::npos ? "" : keys.back().substr(0, dot)) + k;
      }
      keys.push_back(k);
      at = cells[0].find('`', close + 1);
    }
    std::vector<std::string> defaults = split_top_level(cells[1]);
    if (defaults.size() != keys.size()) defaults.assign(keys.size(), cells[1]);
    for (const std::string& prefix : *prefixes) {
      for (std::size_t i = 0; i < keys.size(); ++i) {
        rows.push_back({n, prefix.empty() ? keys[i] : prefix + "." + keys[i], defaults[i]});
      }
    }
  }
  return rows;
}

void flatten(const nlohmann::json& j, const std::string& prefix,
             std::map<std::string, nlohmann::json>& out) {
  for (const auto& [k, v] : j.items()) {
    const std::string path = prefix.empty() ? k : prefix + "." + k;
    if (v.is_object()) {
      flatten(v, path, out);
    } else {
      out[path] = v;
    }
  }
}

}  // namespace

TEST(ConfigKeys, EveryKeyOnceWithADefaultOrADescription) {
  for (const KeyDefaults& listing : {daemon::default_file_keys(), daemon::documented_keys()}) {
    for (const auto& [path, k] : by_path(listing)) {
      EXPECT_TRUE(k.value || !k.described.empty())
          << path << ": a key with no default needs docs/config.md's text for it";
    }
  }
}

TEST(ConfigKeys, DocsListExactlyTheTablesKeysWithTheirDefaults) {
  const auto keys = by_path(daemon::documented_keys());
  std::vector<std::string> problems;
  const std::vector<DocRow> rows =
      doc_rows(read_text(test::source_dir() / "docs/config.md"), problems);
  ASSERT_GT(rows.size(), 200u) << "docs/config.md's key tables were not found";
  std::set<std::string> documented;
  for (const DocRow& row : rows) {
    const auto at = keys.find(row.path);
    if (at == keys.end()) {
      // A row with no default names a sub-object ("api", "map.beam.fan") of listed keys.
      const bool object = row.cell.empty() && std::any_of(keys.begin(), keys.end(), [&](auto& k) {
                            return k.first.rfind(row.path + ".", 0) == 0;
                          });
      if (!object) {
        problems.push_back(fmt::format("line {}: {} is not a key", row.line, row.path));
      }
      continue;
    }
    if (!documented.insert(row.path).second) {
      problems.push_back(fmt::format("line {}: {} is listed twice", row.line, row.path));
    }
    const KeyDefault& k = at->second;
    if (!k.described.empty()) {
      if (row.cell != k.described) {
        problems.push_back(fmt::format("line {}: {}'s default reads \"{}\", the table says \"{}\"",
                                       row.line, row.path, row.cell, k.described));
      }
      continue;
    }
    const auto value = cell_value(row.cell);
    if (!value || !same_value(*value, *k.value)) {
      problems.push_back(fmt::format("line {}: {}'s default reads {}, the table's is {}", row.line,
                                     row.path, row.cell, k.value->dump()));
    }
  }
  for (const auto& [path, k] : keys) {
    if (!documented.contains(path)) {
      problems.push_back(fmt::format("{} (default {}) is not in docs/config.md", path,
                                     k.value ? k.value->dump() : k.described));
    }
  }
  EXPECT_TRUE(problems.empty()) << fmt::format("{}", fmt::join(problems, "\n"));
}

TEST(ConfigKeys, SampleShowsEveryKeyWithItsDefault) {
  const auto keys = by_path(daemon::default_file_keys());
  const nlohmann::json sample =
      nlohmann::json::parse(read_text(test::source_dir() / "systemd/cavemapd.sample.json"), nullptr,
                            /*allow_exceptions=*/true, /*ignore_comments=*/true);
  std::map<std::string, nlohmann::json> shown;
  flatten(sample, "", shown);
  std::vector<std::string> problems;
  for (const auto& [path, value] : shown) {
    const auto at = keys.find(path);
    if (at == keys.end()) {
      problems.push_back(fmt::format("{} is not a key", path));
    } else if (!at->second.value) {
      problems.push_back(fmt::format("{} has no default: show it commented out", path));
    } else if (!same_value(value, *at->second.value)) {
      problems.push_back(fmt::format("{} shows {}, its default is {}", path, value.dump(),
                                     at->second.value->dump()));
    }
  }
  for (const auto& [path, k] : keys) {
    if (k.value && !shown.contains(path)) {
      problems.push_back(fmt::format("{} (default {}) is missing", path, k.value->dump()));
    }
  }
  EXPECT_TRUE(problems.empty()) << fmt::format("{}", fmt::join(problems, "\n"));
}

// Writing every default down changes nothing: each table's value is what its read takes back.
TEST(ConfigKeys, EveryDefaultWrittenOutReadsBackAsTheDefault) {
  nlohmann::json file = nlohmann::json::object();
  for (const KeyDefault& k : daemon::default_file_keys()) {
    if (!k.value) continue;
    nlohmann::json* at = &file;
    std::string rest = k.path;
    for (auto dot = rest.find('.'); dot != std::string::npos; dot = rest.find('.')) {
      at = &(*at)[rest.substr(0, dot)];
      rest = rest.substr(dot + 1);
    }
    (*at)[rest] = *k.value;
  }
  const auto written = daemon::parse_config(file.dump());
  ASSERT_TRUE(written) << written.error();
  const auto empty = daemon::parse_config(R"({"devices": {"sonar": {}, "rov": {}, "tether": {},
                                              "gps": {}}})");
  ASSERT_TRUE(empty) << empty.error();
  EXPECT_EQ(written->map, empty->map);
  EXPECT_EQ(written->api.max_queue_bytes, empty->api.max_queue_bytes);
  EXPECT_EQ(written->api.http.max_queue_bytes, empty->api.http.max_queue_bytes);
  EXPECT_EQ(written->acquisition_log.rotate_bytes, empty->acquisition_log.rotate_bytes);
  EXPECT_EQ(written->acquisition_log.low_space_warn_bytes,
            empty->acquisition_log.low_space_warn_bytes);
  EXPECT_EQ(written->log_level, empty->log_level);
  EXPECT_EQ(written->nmea.sentences.talker, empty->nmea.sentences.talker);
  ASSERT_EQ(written->devices.size(), empty->devices.size());
  for (std::size_t i = 0; i < written->devices.size(); ++i) {
    EXPECT_EQ(written->devices[i].describe_link(), empty->devices[i].describe_link());
    EXPECT_EQ(written->devices[i].driver, empty->devices[i].driver);
  }
}
