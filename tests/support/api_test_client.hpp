#pragma once
// A small blocking API client for end-to-end tests (JSON lines over TCP, with deadlines).

#include <chrono>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace cavemap::test {

class ApiTestClient {
 public:
  // Connects to 127.0.0.1:port, retrying until `timeout` (the daemon may still be starting).
  static std::optional<ApiTestClient> connect(unsigned port, std::chrono::milliseconds timeout);
  ApiTestClient(ApiTestClient&& o) noexcept : fd_(o.fd_), pending_(std::move(o.pending_)) {
    o.fd_ = -1;
  }
  ApiTestClient(const ApiTestClient&) = delete;
  ~ApiTestClient();

  bool send_line(const std::string& line);
  // The next line as JSON, or nullopt on timeout / EOF / a line that is not JSON.
  std::optional<nlohmann::json> read_json(
      std::chrono::milliseconds timeout = std::chrono::seconds(5));
  // Sends the request and returns the first reply with "class" == cls (skipping others).
  std::optional<nlohmann::json> request(const nlohmann::json& req, const std::string& cls);
  // True if the server closed the connection within the timeout.
  bool wait_closed(std::chrono::milliseconds timeout);

 private:
  explicit ApiTestClient(int fd) : fd_(fd) {}
  std::optional<std::string> read_line(std::chrono::milliseconds timeout);
  int fd_ = -1;
  std::string pending_;
};

}  // namespace cavemap::test
