#pragma once
// The files the viewer page is made of, served by name from a fixed table: the page's own
// (index.html, viewer.js, viewer.css, from the web root) and three.js with its OrbitControls
// (from Debian's libjs-three). Nothing outside the table is ever served, so no request path can
// reach another file, whatever dots or slashes it carries. The files are read once, when the
// server starts: serving them never touches the disk on the event loop.

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace cavemap::viewer {

struct WebFile {
  std::shared_ptr<const std::string> body;
  std::string_view content_type;
  bool cacheable = false;  // three.js: a day; the page's own files: always revalidated
};

class WebFiles {
 public:
  WebFiles() = default;
  WebFiles(std::filesystem::path web_root, std::filesystem::path three_dir);

  // The file for a request target ("/", "/viewer.js?x=1", ...), or null when none is served
  // there. The query string is ignored.
  [[nodiscard]] const WebFile* find(std::string_view target) const;
  // Files of the table that could not be read, as "path: reason" (logged at start: the page
  // cannot work without them, but the server still runs, and says so on "/").
  [[nodiscard]] const std::vector<std::string>& missing() const { return missing_; }

  // share/cavemap/web beside the directory of the running executable (bin/ or sbin/ in the
  // build tree and under the install prefix alike).
  [[nodiscard]] static std::filesystem::path default_web_root();

 private:
  std::map<std::string, WebFile, std::less<>> files_;
  std::vector<std::string> missing_;
};

// The path part of a request target: up to '?' or '#'.
[[nodiscard]] std::string_view target_path(std::string_view target);
// The value of `name` in the target's query string, percent-decoded; empty if absent.
[[nodiscard]] std::string query_parameter(std::string_view target, std::string_view name);

}  // namespace cavemap::viewer
