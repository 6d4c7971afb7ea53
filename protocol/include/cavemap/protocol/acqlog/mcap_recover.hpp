#pragma once
// Finishing an MCAP file that a crash left without its summary (docs/protocols/mcap.md, "Files cut
// short", "Repairing in place"): keep every complete record of the data section, drop the torn
// tail, rebuild the Message Indexes of a last chunk whose index run was cut, and append Data End,
// the summary, the Summary Offsets, the Footer and the magic exactly as a normal close would.

#include <cstdint>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/protocol/acqlog/mcap_reader.hpp"

namespace cavemap::protocol::mcap {

struct RecoveryPlan {
  bool already_complete = false;    // nothing to do: the file has its Footer
  std::uint64_t keep_bytes = 0;     // truncate the file to this length ...
  ByteVector tail;                  // ... then append these bytes
  std::uint64_t dropped_bytes = 0;  // the torn tail (an incomplete record)
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  std::uint64_t rebuilt_message_indexes = 0;
  std::uint64_t bad_chunks = 0;  // kept in the file as they were, left out of the index
  std::vector<ReadIssue> issues;
};

// Plans the repair; applying it is the caller's I/O (truncate, append, fsync). Fails when the
// input is not MCAP or holds no Header (nothing to recover).
[[nodiscard]] tl::expected<RecoveryPlan, ReadError> plan_recovery(Bytes file, std::string library);

}  // namespace cavemap::protocol::mcap
