// Section numbers (§) are those of docs/protocols/seanet.md.
#include "cavemap/protocol/seanet/v4log.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "cavemap/protocol/seanet/message.hpp"
#include "cavemap/protocol/seanet/packet.hpp"

namespace cavemap::protocol::seanet::v4log {
namespace {

// §13 header layout ('<32sIIIIIIIIdd').
constexpr std::size_t kMagicBytes = 32;
constexpr std::size_t kOffVersion = 32;
constexpr std::size_t kOffRegOffset = 36;
constexpr std::size_t kOffDataOffset = 40;
constexpr std::size_t kOffScanLines = 44;
constexpr std::size_t kOffConfigOffset = 48;
constexpr std::size_t kOffExtraOffset = 52;
constexpr std::size_t kOffIndexOffset = 56;
constexpr std::size_t kOffCheckOffset = 60;
constexpr std::size_t kOffLogOpen = 64;
constexpr std::size_t kOffLogClose = 72;
// §13 record layout.
constexpr std::size_t kRecTime = 2;
constexpr std::size_t kRecTx = 10;
constexpr std::size_t kRecRx = 11;
constexpr std::size_t kRecType = 12;
constexpr std::size_t kRecSequence = 13;
constexpr std::size_t kRecNode = 14;
// recLen = packet length + 1 and binLen = packet length - 6, so binLen = recLen - 7 (§13).
constexpr std::size_t kRecordToBinaryLength = 7;
constexpr std::uint32_t kKnownVersion = 16;  // the 2005 file
constexpr double kSecondsPerDay = 86400.0;
constexpr double kMaxUnixNs = 9.0e18;  // inside int64

double read_f64le(Bytes b, std::size_t off) {
  const std::uint64_t bits = static_cast<std::uint64_t>(read_u32le(b, off)) |
                             (static_cast<std::uint64_t>(read_u32le(b, off + 4)) << 32);
  double d = 0.0;
  std::memcpy(&d, &bits, sizeof d);
  return d;
}

void put_f64le(ByteVector& out, double d) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &d, sizeof d);
  put_u32le(out, static_cast<std::uint32_t>(bits & 0xFFFFFFFFu));
  put_u32le(out, static_cast<std::uint32_t>(bits >> 32));
}

void put_u32_at(ByteVector& out, std::size_t off, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out[off + static_cast<std::size_t>(i)] = (v >> (8 * i)) & 0xFF;
}

const char* region_name(Region r) {
  return r == Region::scanlines ? "scanline" : "config";
}

}  // namespace

std::int64_t tdatetime_to_unix_ns(double t) {
  const double ns = (t - kTDateTimeUnixEpoch) * kSecondsPerDay * 1e9;
  if (!std::isfinite(ns) || std::fabs(ns) > kMaxUnixNs) return 0;
  return std::llround(ns);
}

double unix_ns_to_tdatetime(std::int64_t unix_ns) {
  return static_cast<double>(unix_ns) / 1e9 / kSecondsPerDay + kTDateTimeUnixEpoch;
}

tl::expected<Header, Error> parse_header(Bytes b) {
  if (b.size() < kHeaderBytes) {
    return tl::unexpected(Error{
        fmt::format("V4LOG: {} bytes is shorter than the {}-byte header", b.size(), kHeaderBytes),
        0});
  }
  Header h;
  const std::string_view field = as_chars(b.first(kMagicBytes));
  h.magic = std::string(field.substr(0, field.find('\0')));
  if (!field.starts_with(kMagicPrefix)) {
    return tl::unexpected(Error{fmt::format("V4LOG: file does not start with \"{}\" (starts {})",
                                            kMagicPrefix, hex_dump(b.first(20), 20)),
                                0});
  }
  h.version = read_u32le(b, kOffVersion);
  h.reg_offset = read_u32le(b, kOffRegOffset);
  h.data_offset = read_u32le(b, kOffDataOffset);
  h.scan_lines = read_u32le(b, kOffScanLines);
  h.config_offset = read_u32le(b, kOffConfigOffset);
  h.extra_offset = read_u32le(b, kOffExtraOffset);
  h.index_offset = read_u32le(b, kOffIndexOffset);
  h.check_offset = read_u32le(b, kOffCheckOffset);
  h.log_open = read_f64le(b, kOffLogOpen);
  h.log_close = read_f64le(b, kOffLogClose);

  struct Bound {
    const char* name;
    std::uint32_t value;
  };
  const Bound order[] = {{"RegOffset", h.reg_offset},       {"DataOffset", h.data_offset},
                         {"ConfigOffset", h.config_offset}, {"ExtraOffset", h.extra_offset},
                         {"IndexOffset", h.index_offset},   {"CheckOffset", h.check_offset}};
  if (h.reg_offset < kHeaderBytes) {
    return tl::unexpected(Error{fmt::format("V4LOG: RegOffset {} points inside the {}-byte header",
                                            h.reg_offset, kHeaderBytes),
                                kOffRegOffset});
  }
  for (std::size_t i = 1; i < std::size(order); ++i) {
    if (order[i].value < order[i - 1].value) {
      return tl::unexpected(
          Error{fmt::format("V4LOG: {} {} is before {} {}", order[i].name, order[i].value,
                            order[i - 1].name, order[i - 1].value),
                kOffRegOffset + 4 * i});
    }
  }
  if (h.data_offset - h.reg_offset > kMaxSettingsBytes) {
    return tl::unexpected(Error{fmt::format("V4LOG: settings region of {} bytes exceeds {} bytes",
                                            h.data_offset - h.reg_offset, kMaxSettingsBytes),
                                kOffDataOffset});
  }
  return h;
}

tl::expected<ByteVector, std::string> rebuild_packet(Bytes r) {
  if (r.size() < kRecordHeaderBytes) {
    return tl::unexpected(fmt::format("record of {} bytes is shorter than a record header ({})",
                                      r.size(), kRecordHeaderBytes));
  }
  if (r.size() > kMaxRecordBytes) {
    return tl::unexpected(
        fmt::format("record of {} bytes exceeds {} bytes", r.size(), kMaxRecordBytes));
  }
  const std::size_t rec_len = read_u16le(r, 0);
  if (rec_len != r.size()) {
    return tl::unexpected(
        fmt::format("record length field {} differs from its {} bytes", rec_len, r.size()));
  }
  const std::size_t binary_length = rec_len - kRecordToBinaryLength;
  PacketFields f;
  f.tx_node = r[kRecTx];
  f.rx_node = r[kRecRx];
  f.type = r[kRecType];
  f.sequence = r[kRecSequence];
  f.node = r[kRecNode];
  // §13 step 3: the original count byte is lost; 0 matches real head data, binLen - 5 the rest.
  f.count = f.type == static_cast<std::uint8_t>(MessageType::head_data)
                ? std::uint8_t{0}
                : expected_count(binary_length);
  return build_packet(f, r.subspan(kRecordHeaderBytes));
}

ByteVector record_from_packet(Bytes p, double tdatetime) {
  ByteVector r;
  r.reserve(p.size() + 1);
  put_u16le(r, static_cast<std::uint16_t>(p.size() + 1));
  put_f64le(r, tdatetime);
  r.insert(r.end(), {p[kOffTxNode], p[kOffRxNode], p[kOffType], p[kOffSequence], p[kOffNode]});
  r.insert(r.end(), p.begin() + seanet::kHeaderBytes, p.end() - 1);
  return r;
}

// Parser -------------------------------------------------------------------------------------

Parser::Parser() {
  buffer_.reserve(kMaxRecordBytes);
}

tl::expected<void, Error> Parser::fail(std::string message, std::uint64_t offset) {
  error_ = Error{std::move(message), offset};
  buffer_.clear();
  return tl::unexpected(*error_);
}

std::uint64_t Parser::region_end() const {
  return region_ == Region::scanlines ? header_->config_offset : header_->extra_offset;
}

std::string Parser::where(std::uint64_t offset) const {
  if (!header_) return fmt::format("inside the {}-byte header", kHeaderBytes);
  const Header& h = *header_;
  if (offset < h.reg_offset) return "between the header and the settings";
  if (offset < h.data_offset) {
    return fmt::format("inside the settings region (bytes {}..{})", h.reg_offset, h.data_offset);
  }
  if (offset < h.config_offset) {
    return fmt::format("inside the scanline region (record {} of {})", region_index_ + 1,
                       h.scan_lines);
  }
  if (offset < h.extra_offset) return "inside the config region";
  if (offset < h.index_offset) return "inside the extra region";
  if (offset < h.check_offset) return "inside the index";
  return "after the index";
}

tl::expected<void, Error> Parser::start_stage_after_header(Sink& sink) {
  if (pos_ < header_->reg_offset) {
    stage_ = Stage::gap_to_settings;
  } else {
    stage_ = Stage::settings;
  }
  if (header_->reg_offset == header_->data_offset && stage_ == Stage::settings) {
    sink.on_settings({});
    stage_ = Stage::records;
  }
  return {};
}

tl::expected<void, Error> Parser::finish_record(Sink& sink) {
  const Bytes rec(buffer_.data(), buffer_.size());
  auto packet = rebuild_packet(rec);
  if (!packet) return fail("V4LOG: " + packet.error(), record_offset_);
  packet_ = std::move(*packet);
  Record r;
  r.region = region_;
  r.file_offset = record_offset_;
  r.index = region_index_;
  r.tdatetime = read_f64le(rec, kRecTime);
  const std::int64_t ns = tdatetime_to_unix_ns(r.tdatetime);
  r.time = RxTime{ns, ns};
  r.record = rec;
  r.packet = packet_;
  ++region_index_;
  if (region_ == Region::scanlines) {
    ++summary_.scanline_records;
  } else {
    ++summary_.config_records;
  }
  sink.on_record(r);
  buffer_.clear();
  record_length_ = 0;
  return {};
}

void Parser::advance_regions() {
  while (stage_ == Stage::records && buffer_.empty() && pos_ == region_end()) {
    if (region_ == Region::scanlines) {
      region_ = Region::config;
      region_index_ = 0;
    } else {
      stage_ = Stage::skip_to_end;
    }
  }
}

tl::expected<void, Error> Parser::feed(Bytes chunk, Sink& sink) {
  if (error_) return tl::unexpected(*error_);
  summary_.bytes += chunk.size();
  auto take_into_buffer = [&](std::size_t want) {
    const std::size_t n = std::min(want - buffer_.size(), chunk.size());
    buffer_.insert(buffer_.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n));
    chunk = chunk.subspan(n);
    pos_ += n;
  };
  for (;;) {
    // Region changes consume no bytes, so they run before the chunk-empty test.
    advance_regions();
    if (chunk.empty()) return {};
    switch (stage_) {
      case Stage::header: {
        take_into_buffer(kHeaderBytes);
        if (buffer_.size() < kHeaderBytes) return {};
        auto h = parse_header(Bytes(buffer_.data(), buffer_.size()));
        if (!h) return fail(h.error().message, h.error().offset);
        header_ = std::move(*h);
        buffer_.clear();
        sink.on_header(*header_);
        (void)start_stage_after_header(sink);
        break;
      }
      case Stage::gap_to_settings: {
        const std::size_t n = static_cast<std::size_t>(
            std::min<std::uint64_t>(header_->reg_offset - pos_, chunk.size()));
        chunk = chunk.subspan(n);
        pos_ += n;
        summary_.skipped_bytes += n;
        if (pos_ == header_->reg_offset) (void)start_stage_after_header(sink);
        break;
      }
      case Stage::settings: {
        take_into_buffer(header_->data_offset - header_->reg_offset);
        if (pos_ < header_->data_offset) return {};
        sink.on_settings(as_chars(Bytes(buffer_.data(), buffer_.size())));
        buffer_.clear();
        stage_ = Stage::records;
        break;
      }
      case Stage::records: {
        if (buffer_.empty()) {
          record_offset_ = pos_;
          const std::uint64_t left = region_end() - pos_;
          if (left < kRecordHeaderBytes) {
            return fail(fmt::format("V4LOG: the last {} bytes of the {} region (from byte {}) are "
                                    "too few for a record",
                                    left, region_name(region_), pos_),
                        pos_);
          }
        }
        if (record_length_ == 0) {
          take_into_buffer(2);
          if (buffer_.size() < 2) return {};
          record_length_ = read_u16le(Bytes(buffer_.data(), 2), 0);
          if (record_length_ < kRecordHeaderBytes) {
            return fail(fmt::format("V4LOG: record at byte {} has length {}, shorter than a "
                                    "record header ({})",
                                    record_offset_, record_length_, kRecordHeaderBytes),
                        record_offset_);
          }
          if (record_offset_ + record_length_ > region_end()) {
            return fail(
                fmt::format("V4LOG: record at byte {} (length {}) runs past the end of "
                            "the {} region at byte {}",
                            record_offset_, record_length_, region_name(region_), region_end()),
                record_offset_);
          }
          if (record_length_ > kMaxRecordBytes) {
            return fail(fmt::format("V4LOG: record at byte {} has length {}, over the {}-byte "
                                    "bound of a SeaNet packet",
                                    record_offset_, record_length_, kMaxRecordBytes),
                        record_offset_);
          }
        }
        take_into_buffer(record_length_);
        if (buffer_.size() < record_length_) return {};
        if (auto ok = finish_record(sink); !ok) return ok;
        break;
      }
      case Stage::skip_to_end:
        pos_ += chunk.size();
        summary_.skipped_bytes += chunk.size();
        chunk = {};
        break;
    }
  }
}

tl::expected<Summary, Error> Parser::finish() {
  if (error_) return tl::unexpected(*error_);
  if (stage_ == Stage::header) {
    error_ = Error{pos_ == 0 ? std::string("V4LOG: the file is empty")
                             : fmt::format("V4LOG: file ends at byte {}, inside the {}-byte header",
                                           pos_, kHeaderBytes),
                   0};
    return tl::unexpected(*error_);
  }
  advance_regions();
  if (stage_ != Stage::skip_to_end) {
    // The offset is where the unfinished part starts: a record's first byte, or the end.
    const std::uint64_t from = stage_ == Stage::records && !buffer_.empty() ? record_offset_
                               : stage_ == Stage::settings                  ? header_->reg_offset
                                                                            : pos_;
    error_ = Error{fmt::format("V4LOG: file ends at byte {}, {}", pos_, where(pos_)), from};
    return tl::unexpected(*error_);
  }
  const Header& h = *header_;
  if (pos_ < h.check_offset) {
    summary_.notes.push_back(
        fmt::format("file ends at byte {} {}; every record was read", pos_, where(pos_)));
  }
  if (summary_.scanline_records != h.scan_lines) {
    summary_.notes.push_back(fmt::format("header says {} scanlines, the file holds {}",
                                         h.scan_lines, summary_.scanline_records));
  }
  if (static_cast<std::uint64_t>(h.check_offset - h.index_offset) !=
      static_cast<std::uint64_t>(h.scan_lines) * 4) {
    summary_.notes.push_back(fmt::format("index of {} bytes does not hold {} offsets",
                                         h.check_offset - h.index_offset, h.scan_lines));
  }
  return summary_;
}

// Whole files -------------------------------------------------------------------------------

tl::expected<File, Error> parse(Bytes bytes) {
  struct Collect final : Sink {
    File file;
    void on_header(const Header& h) override { file.header = h; }
    void on_settings(std::string_view text) override { file.settings = std::string(text); }
    void on_record(const Record& r) override {
      file.records.push_back({r.region, r.tdatetime, ByteVector(r.packet.begin(), r.packet.end())});
    }
  } sink;
  Parser parser;
  if (auto ok = parser.feed(bytes, sink); !ok) return tl::unexpected(ok.error());
  auto summary = parser.finish();
  if (!summary) return tl::unexpected(summary.error());
  sink.file.summary = std::move(*summary);
  return std::move(sink.file);
}

ByteVector write(const File& f) {
  ByteVector out(kHeaderBytes, 0);
  const std::string magic = f.header.magic.empty() ? std::string(kMagicPrefix) : f.header.magic;
  std::copy_n(magic.begin(), std::min(magic.size(), kMagicBytes), out.begin());
  const std::size_t reg = out.size();
  out.insert(out.end(), f.settings.begin(), f.settings.end());
  const std::size_t data = out.size();
  std::vector<std::uint32_t> index;
  auto put_records = [&](Region region) {
    for (const OwnedRecord& r : f.records) {
      if (r.region != region) continue;
      if (region == Region::scanlines) index.push_back(static_cast<std::uint32_t>(out.size()));
      const ByteVector rec = record_from_packet(r.packet, r.tdatetime);
      out.insert(out.end(), rec.begin(), rec.end());
    }
  };
  put_records(Region::scanlines);
  const std::size_t config = out.size();
  put_records(Region::config);
  const std::size_t extra = out.size();
  const std::size_t index_offset = out.size();
  for (std::uint32_t o : index) put_u32le(out, o);
  const std::size_t check = out.size();
  out.push_back(0);  // §13: one byte of unknown purpose

  put_u32_at(out, kOffVersion, f.header.version != 0 ? f.header.version : kKnownVersion);
  put_u32_at(out, kOffRegOffset, static_cast<std::uint32_t>(reg));
  put_u32_at(out, kOffDataOffset, static_cast<std::uint32_t>(data));
  put_u32_at(out, kOffScanLines, static_cast<std::uint32_t>(index.size()));
  put_u32_at(out, kOffConfigOffset, static_cast<std::uint32_t>(config));
  put_u32_at(out, kOffExtraOffset, static_cast<std::uint32_t>(extra));
  put_u32_at(out, kOffIndexOffset, static_cast<std::uint32_t>(index_offset));
  put_u32_at(out, kOffCheckOffset, static_cast<std::uint32_t>(check));
  ByteVector times;
  put_f64le(times, f.header.log_open);
  put_f64le(times, f.header.log_close);
  std::copy(times.begin(), times.end(), out.begin() + kOffLogOpen);
  return out;
}

}  // namespace cavemap::protocol::seanet::v4log
