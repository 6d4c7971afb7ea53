#pragma once
// The two SeaNet wire formats of `cavemap decode` (protocol/src/wire_formats.cpp):
//
//   seanet        raw bytes from the head's serial line (seanet::Framer + seanet::Decoder)
//   seanet-v4log  a SeaNet Pro .V4LOG file: its records, rebuilt into packets, through the same
//                 decoder; each record's TDateTime becomes the frame's time
//
// Both take the decoder options of options.hpp (nibble_order, speed_of_sound_mps, mounting).

#include <memory>

#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/common/stream_decoder.hpp"
#include "cavemap/protocol/seanet/decoder.hpp"

namespace cavemap::protocol::seanet {

[[nodiscard]] std::unique_ptr<StreamDecoder> make_stream_decoder(ConfigNode& options);
[[nodiscard]] std::unique_ptr<StreamDecoder> make_v4log_stream_decoder(ConfigNode& options);

// The V4LOG file as a Framer, for any StreamDecoder: frames are rebuilt SeaNet packets. A file
// that breaks off in the middle is reported through the frame decoder made with it (see
// make_v4log_frame_decoder): the framer hands it an empty frame, and it returns the reader's
// error message as a decode error, so `cavemap decode` prints it in the stream. A file cut short
// (found only at finish()) is counted as a bad frame and logged on the "sonar" logger.
struct V4LogPair {
  std::unique_ptr<protocol::Framer> framer;
  std::unique_ptr<FrameDecoder> decoder;
};
[[nodiscard]] V4LogPair make_v4log_pair(DecoderOptions options);

}  // namespace cavemap::protocol::seanet
