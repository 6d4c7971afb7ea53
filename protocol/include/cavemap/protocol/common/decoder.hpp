#pragma once
// Decoding: one framed message into typed records. Errors are values naming what was wrong.

#include <memory>
#include <string>

#include <tl/expected.hpp>

#include "cavemap/protocol/common/framer.hpp"
#include "cavemap/protocol/records.hpp"

namespace cavemap::protocol {

struct DecodeError {
  std::string message;  // e.g. "mtHeadData: Dbytes 794 does not fit a 120-byte packet"
};

using DecodeResult = tl::expected<void, DecodeError>;

class RecordSink {
 public:
  virtual void on_record(Record&& record) = 0;

 protected:
  ~RecordSink() = default;
};

// Stateful per stream where the format needs it (e.g. VideoRay Pro III's plausibility check);
// one instance per device connection.
class FrameDecoder {
 public:
  virtual ~FrameDecoder() = default;
  // A frame that framed correctly but does not decode returns an error and emits nothing.
  virtual DecodeResult decode(const Frame& frame, RecordSink& out) = 0;
};

}  // namespace cavemap::protocol
