#pragma once
// A serial NMEA 0183 listener whose baud rate is hunted (the boat GPS, the Smart Tether): the
// NMEA framer watched by a BaudHunter, the NMEA decoder, the hunter's timer and silence hooks,
// and the silence timeout. A listener names itself and says what its records mean in on_open and
// on_record (calling the hunter's there); it never writes (may_send is the default, nothing).

#include <chrono>
#include <memory>

#include "cavemap/drivers/device_driver.hpp"
#include "cavemap/drivers/gps/baud_hunter.hpp"

namespace cavemap::drivers::gps {

class HuntingNmeaListener : public DeviceDriver {
 public:
  HuntingNmeaListener(const BaudHunter::Options& hunt, std::chrono::milliseconds silence)
      : hunter_(hunt), silence_(silence) {}

  [[nodiscard]] std::unique_ptr<protocol::Framer> make_framer() final;
  [[nodiscard]] std::unique_ptr<protocol::FrameDecoder> make_decoder() final;
  void on_timer(int id, DriverContext& ctx) final { hunter_.on_timer(id, ctx); }
  void on_silent(DriverContext& ctx) final { hunter_.on_silent(ctx); }
  [[nodiscard]] std::chrono::milliseconds silence_timeout() const final { return silence_; }

 protected:
  BaudHunter hunter_;

 private:
  std::chrono::milliseconds silence_;
};

}  // namespace cavemap::drivers::gps
