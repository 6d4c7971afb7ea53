#include "api_client.hpp"

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <istream>

#include <fmt/format.h>
#include <boost/asio/connect.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/write.hpp>

#include "subcommands.hpp"

namespace cavemap::tools {

void add_endpoint_options(CLI::App& cmd, ApiEndpoint& endpoint) {
  cmd.add_option("--host", endpoint.host, "daemon address")->capture_default_str();
  cmd.add_option("--port", endpoint.port, "API port")->capture_default_str();
  cmd.add_option("--token", endpoint.token,
                 "API token (when the daemon requires one; other users see it in ps: prefer "
                 "--token-file or CAVEMAP_TOKEN)");
  cmd.add_option("--token-file", endpoint.token_file,
                 "read the API token from the first line of this file");
}

std::string resolve_token(const ApiEndpoint& endpoint) {
  if (!endpoint.token.empty()) return endpoint.token;
  if (!endpoint.token_file.empty()) {
    std::ifstream in(endpoint.token_file);
    std::string line;
    if (!in || !std::getline(in, line)) {
      throw CommandError(fmt::format("--token-file {}: cannot read a token from it: {}",
                                     endpoint.token_file,
                                     in ? "the file is empty" : std::strerror(errno)));
    }
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    if (line.empty()) {
      throw CommandError(
          fmt::format("--token-file {}: its first line is empty", endpoint.token_file));
    }
    return line;
  }
  const char* env = std::getenv("CAVEMAP_TOKEN");
  return env != nullptr ? env : "";
}

ApiClient::ApiClient(const ApiEndpoint& endpoint, std::chrono::milliseconds timeout)
    : socket_(io_), endpoint_(endpoint), timeout_(timeout) {
  endpoint_.token = resolve_token(endpoint);
  boost::system::error_code ec;
  boost::asio::ip::tcp::resolver resolver(io_);
  const auto results = resolver.resolve(endpoint.host, std::to_string(endpoint.port), ec);
  if (!ec) boost::asio::connect(socket_, results, ec);
  if (ec) {
    throw CommandError(fmt::format("cannot reach cavemapd at {}:{}: {}", endpoint.host,
                                   endpoint.port, ec.message()));
  }
  greeting_ = read_line();
  if (greeting_.value("class", "") != "VERSION") {
    throw CommandError(
        fmt::format("{}:{} is not cavemapd (no VERSION greeting)", endpoint.host, endpoint.port));
  }
}

nlohmann::json ApiClient::read_line() {
  // Run the async read with a deadline so a stuck daemon cannot hang the CLI.
  boost::system::error_code result = boost::asio::error::would_block;
  boost::asio::async_read_until(socket_, buffer_, '\n',
                                [&](boost::system::error_code ec, std::size_t) { result = ec; });
  io_.restart();
  io_.run_for(timeout_);
  if (result == boost::asio::error::would_block) {
    socket_.cancel();
    io_.restart();
    io_.run();
    throw CommandError(fmt::format("cavemapd at {}:{} did not answer within {} ms", endpoint_.host,
                                   endpoint_.port, timeout_.count()));
  }
  if (result) {
    throw CommandError(fmt::format("connection to cavemapd lost: {}", result.message()));
  }
  std::istream in(&buffer_);
  std::string line;
  std::getline(in, line);
  auto j = nlohmann::json::parse(line, nullptr, false);
  if (j.is_discarded()) throw CommandError("cavemapd sent a line that is not JSON");
  return j;
}

nlohmann::json ApiClient::request(nlohmann::json request, std::string_view expect) {
  if (!endpoint_.token.empty()) request["token"] = endpoint_.token;
  const std::string line = request.dump() + "\n";
  boost::system::error_code ec;
  boost::asio::write(socket_, boost::asio::buffer(line), ec);
  if (ec) throw CommandError(fmt::format("cannot send to cavemapd: {}", ec.message()));
  for (;;) {
    nlohmann::json reply = read_line();
    const std::string cls = reply.value("class", "");
    if (cls == "ERROR") throw CommandError("cavemapd: " + reply.value("message", "error"));
    if (cls == expect) return reply;
  }
}

}  // namespace cavemap::tools
