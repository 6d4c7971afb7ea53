#include "cavemap/drivers/transport.hpp"

#include <boost/asio/error.hpp>
#include <boost/system/error_code.hpp>

namespace cavemap::drivers {
namespace {

class LinkCategory final : public std::error_category {
 public:
  [[nodiscard]] const char* name() const noexcept override { return "link"; }
  [[nodiscard]] std::string message(int v) const override {
    return v == static_cast<int>(LinkErrc::end_of_file) ? "end of file (hung up)" : "link error";
  }
};

}  // namespace

const std::error_category& link_category() {
  static const LinkCategory kCategory;
  return kCategory;
}

std::error_code to_std_error(const boost::system::error_code& ec) {
  if (!ec) return {};
  if (ec == boost::asio::error::eof) return make_error_code(LinkErrc::end_of_file);
  if (ec.category() == boost::system::system_category() ||
      ec.category() == boost::system::generic_category()) {
    return {ec.value(), std::generic_category()};
  }
  return ec;  // Boost's own conversion keeps the message
}

}  // namespace cavemap::drivers
