#pragma once
// How a VideoRay decoder reports what it counted ("implausible_jumps", "other_devices", ...) to
// whoever runs it: a driver forwards them to the device status (DriverContext::count), the
// command-line decoder ignores them.

#include <functional>
#include <string_view>

namespace cavemap::protocol::videoray {

using CountHook = std::function<void(std::string_view counter)>;

}  // namespace cavemap::protocol::videoray
