#include "cavemap/daemon/watch_hub.hpp"

#include <cmath>

#include <fmt/format.h>

namespace cavemap::daemon {

WatchHub::WatchHub(ApiServer& api) {
  api.add_command("watch", [this](const nlohmann::json& request, ApiConnection& client) {
    handle_watch(request, client);
  });
}

void WatchHub::add_stream(std::string name, double max_rate_hz, double default_rate_hz,
                          std::string description) {
  streams_[std::move(name)] = Stream{max_rate_hz, default_rate_hz, std::move(description)};
}

bool WatchHub::watched(std::string_view stream) const {
  for (const auto& [id, w] : watchers_) {
    if (w.streams.find(stream) != w.streams.end() && !w.client.expired()) return true;
  }
  return false;
}

std::size_t WatchHub::watchers() const {
  std::size_t n = 0;
  for (const auto& [id, w] : watchers_) n += w.client.expired() ? 0u : 1u;
  return n;
}

void WatchHub::prune() {
  std::erase_if(watchers_, [](const auto& kv) {
    auto c = kv.second.client.lock();
    return !c || !c->is_open();
  });
}

void WatchHub::publish(std::string_view stream, const nlohmann::json& event,
                       std::int64_t steady_ns) {
  std::string line;  // rendered once, on the first client that takes it
  bool any_closed = false;
  for (auto& [id, w] : watchers_) {
    auto sub = w.streams.find(stream);
    if (sub == w.streams.end()) continue;
    auto client = w.client.lock();
    if (!client || !client->is_open()) {
      any_closed = true;
      continue;
    }
    Subscription& s = sub->second;
    if (s.min_interval_ns > 0 && s.last_sent_ns &&
        steady_ns - *s.last_sent_ns < s.min_interval_ns) {
      ++skipped_;
      continue;
    }
    s.last_sent_ns = steady_ns;
    if (line.empty()) {
      line = event.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
      line.push_back('\n');
      ++published_;
    }
    client->send_line(line);  // may drop the client if it is too far behind
  }
  if (any_closed) prune();
}

void WatchHub::handle_watch(const nlohmann::json& request, ApiConnection& client) {
  const auto enable_it = request.find("enable");
  if (enable_it != request.end() && !enable_it->is_boolean()) {
    client.send(ApiServer::error("\"enable\" must be true or false"));
    return;
  }
  const bool enable = enable_it == request.end() || enable_it->get<bool>();
  std::map<std::string, Subscription, std::less<>> wanted;
  nlohmann::json effective = nlohmann::json::object();
  if (enable) {
    std::string known;
    for (const auto& [name, _] : streams_) known += (known.empty() ? "" : ", ") + name;
    const auto it = request.find("streams");
    nlohmann::json asked = it == request.end() ? nlohmann::json::array({"device"}) : *it;
    if (asked == "all") {
      asked = nlohmann::json::array();
      for (const auto& [name, _] : streams_) asked.push_back(name);
    }
    if (asked.is_array()) {
      nlohmann::json as_object = nlohmann::json::object();
      for (const auto& name : asked) {
        if (!name.is_string()) {
          client.send(ApiServer::error("\"streams\" must list stream names"));
          return;
        }
        as_object[name.get<std::string>()] = nullptr;  // the stream's default rate
      }
      asked = std::move(as_object);
    }
    if (!asked.is_object()) {
      client.send(ApiServer::error(
          "\"streams\" must be \"all\", a list of names, or an object of name: rate in Hz"));
      return;
    }
    for (const auto& [name, rate_value] : asked.items()) {
      const auto stream = streams_.find(name);
      if (stream == streams_.end()) {
        client.send(
            ApiServer::error(fmt::format("unknown stream \"{}\" (known: {})", name, known)));
        return;
      }
      double rate = stream->second.default_rate_hz;
      if (!rate_value.is_null()) {
        if (!rate_value.is_number() || !std::isfinite(rate_value.get<double>()) ||
            rate_value.get<double>() <= 0) {
          client.send(ApiServer::error(
              fmt::format("stream \"{}\": the rate must be a number of Hz above 0", name)));
          return;
        }
        rate = rate_value.get<double>();
      }
      if (stream->second.max_rate_hz > 0) {
        rate = rate > 0 ? std::min(rate, stream->second.max_rate_hz) : stream->second.max_rate_hz;
      }
      Subscription s;
      s.min_interval_ns = rate > 0 ? static_cast<std::int64_t>(1e9 / rate) : 0;
      wanted[name] = s;
      effective[name] = rate > 0 ? nlohmann::json(rate) : nlohmann::json("all");
    }
  }
  if (wanted.empty()) {
    watchers_.erase(client.id());
    client.set_watching(false);
  } else {
    watchers_[client.id()] = Watcher{client.weak_from_this(), std::move(wanted)};
    client.set_watching(true);
  }
  client.send({{"class", "WATCH"}, {"enable", !effective.empty()}, {"streams", effective}});
}

}  // namespace cavemap::daemon
