#pragma once
// A blocking client of cavemapd's JSON-lines API, for the CLI.

#include <chrono>
#include <string>

#include <CLI/CLI.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/streambuf.hpp>
#include <nlohmann/json.hpp>

namespace cavemap::tools {

struct ApiEndpoint {
  std::string host = "127.0.0.1";
  unsigned port = 4730;
  // The API token: --token, else the first line of --token-file, else $CAVEMAP_TOKEN (a
  // token on the command line is visible to every user in `ps`).
  std::string token;
  std::string token_file;
};

// --host, --port, --token, --token-file on a subcommand that talks to the daemon.
void add_endpoint_options(CLI::App& cmd, ApiEndpoint& endpoint);
// The token the endpoint's options and the environment give; CommandError if the file given
// cannot be read.
[[nodiscard]] std::string resolve_token(const ApiEndpoint& endpoint);

class ApiClient {
 public:
  // Connects and reads the VERSION greeting. Throws CommandError naming the endpoint.
  explicit ApiClient(const ApiEndpoint& endpoint,
                     std::chrono::milliseconds timeout = std::chrono::seconds(5));
  [[nodiscard]] const nlohmann::json& greeting() const { return greeting_; }
  // Sends one request (the token is added) and returns the first reply of class `expect`;
  // an ERROR reply throws CommandError with its message.
  nlohmann::json request(nlohmann::json request, std::string_view expect);
  // The next line from the server; CommandError if none arrives within the timeout.
  nlohmann::json read_line();
  void set_timeout(std::chrono::milliseconds timeout) { timeout_ = timeout; }

 private:
  boost::asio::io_context io_;
  boost::asio::ip::tcp::socket socket_;
  boost::asio::streambuf buffer_;
  ApiEndpoint endpoint_;
  std::chrono::milliseconds timeout_;
  nlohmann::json greeting_;
};

}  // namespace cavemap::tools
