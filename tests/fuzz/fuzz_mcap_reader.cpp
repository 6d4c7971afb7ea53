// The MCAP reader and the recovery on any input: never a crash, a hang or an unbounded
// allocation; and whatever the reader accepts, the recovery turns into a complete file that
// reads back with the same messages.
#include <cstdint>

#include "cavemap/protocol/acqlog/mcap_reader.hpp"
#include "cavemap/protocol/acqlog/mcap_recover.hpp"

namespace {

using namespace cavemap::protocol;

class Count final : public mcap::McapVisitor {
 public:
  void on_message(const mcap::MessageView& m, const mcap::Channel&,
                  const mcap::MessagePosition&) override {
    ++messages;
    for (const std::uint8_t b : m.data) sum += b;  // touch every byte handed out
  }
  std::uint64_t messages = 0;
  std::uint64_t sum = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Bytes file(data, size);
  Count count;
  auto scanned = mcap::scan(file, count);
  (void)mcap::read_summary(file);
  if (!scanned) return 0;
  auto plan = mcap::plan_recovery(file, "fuzz");
  if (!plan || plan->already_complete) return 0;
  const ByteVector fixed = plan->apply(file);
  if (fixed.size() != plan->output_bytes) __builtin_trap();
  Count again;
  auto rescanned = mcap::scan(fixed, again);
  if (!rescanned || !rescanned->complete || rescanned->damaged_count != 0) __builtin_trap();
  // The repaired file holds what the damaged one held, minus what the scan already skipped:
  // never more, never different.
  if (again.messages != count.messages || again.sum != count.sum) __builtin_trap();
  if (!mcap::read_summary(fixed)) __builtin_trap();
  return 0;
}
