// golden_spec_check SPEC.jsonl ACTUAL.jsonl: compares what `cavemap decode` printed with
// expectations written by hand from the protocol's specification (tests/golden/README.md).
//
// A spec file holds one JSON object per record, in order, and `//` comment lines that show how
// each value was worked out. Every record of the output must have its spec line, and each spec
// line names every key of its record (a decoder that adds, drops or renames a field fails),
// except that a line with "_subset": true lets the record have keys the spec does not list.
// Numbers agree within 1e-6 (absolute, or relative for magnitudes above 1) unless the line sets
// "_tolerance"; hand arithmetic is written to six or so significant digits, not to the last
// bit. Strings, booleans, nulls and array lengths must be equal.
//
// Exit code 0 when everything agrees; 1 with one line per disagreement otherwise; 2 for a spec
// or output that cannot be read.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace {

using nlohmann::json;

struct Line {
  int number = 0;  // in its file, from 1
  json value;
};

// Non-empty lines that are not comments, parsed; a line that is not JSON is an error.
bool read_lines(const char* path, bool comments, std::vector<Line>& out) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "golden_spec_check: cannot read %s\n", path);
    return false;
  }
  std::string text;
  for (int n = 1; std::getline(in, text); ++n) {
    const auto first = text.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;
    if (comments && text.compare(first, 2, "//") == 0) continue;
    json j = json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      std::fprintf(stderr, "golden_spec_check: %s:%d is not a JSON object\n", path, n);
      return false;
    }
    out.push_back({n, std::move(j)});
  }
  return true;
}

struct Comparison {
  double tolerance = 1e-6;
  bool subset = false;
  std::vector<std::string> problems;

  void compare(const std::string& where, const json& want, const json& got) {
    if (want.is_number() && got.is_number()) {
      const double w = want.get<double>(), g = got.get<double>();
      if (std::abs(w - g) > tolerance * std::max(1.0, std::abs(w))) {
        problems.push_back(fmt::format("{}: expected {}, got {}", where, want.dump(), got.dump()));
      }
      return;
    }
    if (want.type() != got.type()) {
      problems.push_back(fmt::format("{}: expected {}, got {}", where, want.dump(), got.dump()));
      return;
    }
    if (want.is_object()) {
      for (const auto& [key, value] : want.items()) {
        if (key.starts_with("_")) continue;  // directives of the spec line
        const auto it = got.find(key);
        if (it == got.end()) {
          problems.push_back(fmt::format("{}.{}: missing (expected {})", where, key, value.dump()));
        } else {
          compare(where + "." + key, value, *it);
        }
      }
      if (!subset) {
        for (const auto& [key, value] : got.items()) {
          if (!want.contains(key)) {
            problems.push_back(
                fmt::format("{}.{}: not in the spec (got {})", where, key, value.dump()));
          }
        }
      }
      return;
    }
    if (want.is_array()) {
      if (want.size() != got.size()) {
        problems.push_back(
            fmt::format("{}: expected {} elements, got {}", where, want.size(), got.size()));
        return;
      }
      for (std::size_t i = 0; i < want.size(); ++i) {
        compare(fmt::format("{}[{}]", where, i), want[i], got[i]);
      }
      return;
    }
    if (want != got) {
      problems.push_back(fmt::format("{}: expected {}, got {}", where, want.dump(), got.dump()));
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: golden_spec_check SPEC.jsonl ACTUAL.jsonl\n");
    return 2;
  }
  std::vector<Line> spec, actual;
  if (!read_lines(argv[1], true, spec) || !read_lines(argv[2], false, actual)) return 2;
  std::vector<std::string> problems;
  for (std::size_t i = 0; i < std::max(spec.size(), actual.size()); ++i) {
    if (i >= spec.size()) {
      problems.push_back(
          fmt::format("record {}: not in the spec: {}", i + 1, actual[i].value.dump()));
      continue;
    }
    if (i >= actual.size()) {
      problems.push_back(
          fmt::format("record {} (spec line {}): missing from the output", i + 1, spec[i].number));
      continue;
    }
    Comparison c;
    c.tolerance = spec[i].value.value("_tolerance", 1e-6);
    c.subset = spec[i].value.value("_subset", false);
    c.compare(fmt::format("record {} (spec line {})", i + 1, spec[i].number), spec[i].value,
              actual[i].value);
    problems.insert(problems.end(), c.problems.begin(), c.problems.end());
  }
  for (const std::string& p : problems) std::printf("%s\n", p.c_str());
  if (!problems.empty()) {
    std::printf("%zu disagreements between %s and the decoder\n", problems.size(), argv[1]);
    return 1;
  }
  std::printf("%zu records agree with %s\n", actual.size(), argv[1]);
  return 0;
}
