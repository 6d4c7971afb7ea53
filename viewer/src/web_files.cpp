#include "cavemap/viewer/web_files.hpp"

#include <array>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <system_error>

namespace cavemap::viewer {
namespace {

// A page file is a few hundred kilobytes at most (three.min.js is 850 kB).
constexpr std::uintmax_t kMaxFileBytes = 8 << 20;

struct Entry {
  std::string_view url;
  int root;  // 0 the web root, 1 three.js
  std::string_view relative;
  std::string_view content_type;
};
constexpr std::array kTable = {
    Entry{"/", 0, "index.html", "text/html; charset=utf-8"},
    Entry{"/index.html", 0, "index.html", "text/html; charset=utf-8"},
    Entry{"/viewer.js", 0, "viewer.js", "text/javascript; charset=utf-8"},
    Entry{"/viewer.css", 0, "viewer.css", "text/css; charset=utf-8"},
    Entry{"/three/three.min.js", 1, "three.min.js", "text/javascript; charset=utf-8"},
    Entry{"/three/OrbitControls.js", 1, "examples/js/controls/OrbitControls.js",
          "text/javascript; charset=utf-8"},
};

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

WebFiles::WebFiles(std::filesystem::path web_root, std::filesystem::path three_dir) {
  std::map<std::filesystem::path, std::shared_ptr<const std::string>> loaded;
  for (const Entry& e : kTable) {
    const std::filesystem::path file = (e.root == 0 ? web_root : three_dir) / e.relative;
    auto it = loaded.find(file);
    if (it == loaded.end()) {
      std::error_code ec;
      const auto size = std::filesystem::file_size(file, ec);
      std::shared_ptr<const std::string> body;
      if (ec) {
        missing_.push_back(file.string() + ": " + ec.message());
      } else if (size > kMaxFileBytes) {
        missing_.push_back(file.string() + ": larger than 8 MiB");
      } else {
        std::ifstream in(file, std::ios::binary);
        std::ostringstream text;
        text << in.rdbuf();
        if (!in) {
          missing_.push_back(file.string() + ": cannot be read");
        } else {
          body = std::make_shared<const std::string>(text.str());
        }
      }
      it = loaded.emplace(file, body).first;
    }
    if (it->second) files_[std::string(e.url)] = WebFile{it->second, e.content_type, e.root == 1};
  }
}

const WebFile* WebFiles::find(std::string_view target) const {
  const auto it = files_.find(target_path(target));
  return it == files_.end() ? nullptr : &it->second;
}

std::filesystem::path WebFiles::default_web_root() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "share/cavemap/web";
  return exe.parent_path().parent_path() / "share" / "cavemap" / "web";
}

std::string_view target_path(std::string_view target) {
  return target.substr(0, target.find_first_of("?#"));
}

std::string query_parameter(std::string_view target, std::string_view name) {
  const auto q = target.find('?');
  if (q == std::string_view::npos) return {};
  std::string_view query = target.substr(q + 1);
  query = query.substr(0, query.find('#'));
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const auto eq = pair.find('=');
    if (pair.substr(0, eq) == name) {
      const std::string_view raw = eq == std::string_view::npos ? "" : pair.substr(eq + 1);
      std::string value;
      for (std::size_t i = 0; i < raw.size(); ++i) {
        if (raw[i] == '+') {
          value.push_back(' ');
        } else if (raw[i] == '%' && i + 2 < raw.size() && hex_value(raw[i + 1]) >= 0 &&
                   hex_value(raw[i + 2]) >= 0) {
          value.push_back(static_cast<char>(hex_value(raw[i + 1]) * 16 + hex_value(raw[i + 2])));
          i += 2;
        } else {
          value.push_back(raw[i]);
        }
      }
      return value;
    }
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return {};
}

}  // namespace cavemap::viewer
