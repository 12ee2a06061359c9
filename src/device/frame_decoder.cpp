// The frame decoder (see frame_decoder.hpp).
#include "device/frame_decoder.hpp"

namespace ps {

namespace {

// A jump forward by more than this is taken as a device reset or a reordering, not
// as lost frames (about nine minutes at 60 Hz).
constexpr std::uint16_t kMaxGap = 32768;

}  // namespace

void FrameDecoder::reset() {
  length_ = 0;
  overflow_ = false;
  synced_ = false;
  have_sequence_ = false;
}

void FrameDecoder::feed(std::span<const std::uint8_t> bytes, const Sink& sink) {
  stats_.bytes += bytes.size();
  for (const std::uint8_t byte : bytes) {
    if (byte == 0) {
      end_frame(sink);
      continue;
    }
    if (length_ < frame_.size()) {
      frame_[length_] = byte;
    } else {
      overflow_ = true;
    }
    ++length_;
  }
}

void FrameDecoder::end_frame(const Sink& sink) {
  const std::size_t length = length_;
  const bool overflow = overflow_;
  length_ = 0;
  overflow_ = false;
  // Whatever came before the first delimiter may be the tail of a frame: if it is not
  // a sound packet it is not counted as a bad frame, only as discarded bytes.
  const bool first = !synced_;
  synced_ = true;
  if (length == 0) return;  // back-to-back delimiters carry nothing
  std::array<std::uint8_t, PUPPET_MAX_PACKET> packet{};
  const std::size_t decoded =
      overflow ? 0 : puppet_cobs_decode(frame_.data(), length, packet.data(), packet.size());
  if (decoded == 0 || puppet_packet_ok(packet.data(), decoded) == 0) {
    stats_.bytes_discarded += length + 1;
    if (!first) ++stats_.bad_frames;
    return;
  }
  DevicePacket out;
  out.type = packet[0];
  out.sequence = puppet_get_u16(packet.data() + 1);
  out.body_length = static_cast<std::uint8_t>(decoded - PUPPET_HEADER - PUPPET_CRC);
  std::copy_n(packet.begin() + PUPPET_HEADER, out.body_length, out.body.begin());
  ++stats_.packets;
  if (out.type == PUPPET_SAMPLE) {
    if (have_sequence_) {
      const auto gap = static_cast<std::uint16_t>(out.sequence - last_sequence_ - 1);
      if (gap < kMaxGap) stats_.dropped_frames += gap;
    }
    have_sequence_ = true;
    last_sequence_ = out.sequence;
  } else if (out.type == PUPPET_HELLO) {
    // A HELLO starts the count afresh: after a reset the device numbers from 0 again.
    have_sequence_ = true;
    last_sequence_ = out.sequence;
  }
  sink(out);
}

}  // namespace ps
