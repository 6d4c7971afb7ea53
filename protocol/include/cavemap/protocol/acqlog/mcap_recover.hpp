#pragma once
// Finishing an MCAP file that a crash or damage left unreadable as a whole: keep every record a
// reader can still read, leave out what it cannot (a torn tail, damaged regions, chunks whose
// CRC fails), restore Channel records the damage took from the summary, rebuild the Message
// Indexes of a last chunk whose index run was cut, and append Data End, the summary, the
// Summary Offsets, the Footer and the magic exactly as a normal close would
// (docs/acquisition-log.md, "Tools").
//
// The plan is a list of pieces: ranges of the input copied as they are, and new bytes. The
// recovered file is always a new file: the caller writes the pieces elsewhere and never
// changes the input.

#include <cstdint>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/protocol/acqlog/mcap_reader.hpp"

namespace cavemap::protocol::mcap {

struct RecoveryPiece {
  std::uint64_t offset = 0;  // a range of the input (when `bytes` is empty) ...
  std::uint64_t length = 0;
  ByteVector bytes;  // ... or new bytes
  [[nodiscard]] std::uint64_t size() const { return bytes.empty() ? length : bytes.size(); }
};

struct RecoveryPlan {
  bool already_complete = false;  // nothing to do: complete, undamaged, summary readable
  std::vector<RecoveryPiece> pieces;
  std::uint64_t output_bytes = 0;
  std::uint64_t kept_bytes = 0;       // of the input, copied as they were
  std::uint64_t dropped_bytes = 0;    // of the input, left out (all the causes below)
  std::uint64_t torn_tail_bytes = 0;  // an incomplete record or zero-filled space at the end
  std::vector<DamagedRegion> damaged;
  std::uint64_t damaged_bytes = 0;
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  std::uint64_t rebuilt_message_indexes = 0;
  std::uint64_t bad_chunks = 0;
  std::uint64_t restored_channels = 0;
  // What the input's own summary counted (a complete file), against `messages` kept.
  std::optional<std::uint64_t> summary_messages;
  std::vector<ReadIssue> issues;

  // The recovered file in memory (tests, the fuzzer); the tools stream the pieces instead.
  [[nodiscard]] ByteVector apply(Bytes input) const;
};

// Plans the repair. Fails when the input is not MCAP or holds no Header (nothing to recover).
[[nodiscard]] tl::expected<RecoveryPlan, ReadError> plan_recovery(Bytes file, std::string library);

}  // namespace cavemap::protocol::mcap
