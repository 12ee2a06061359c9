// Frames for each packet type and typed views of decoded packets (see packets.hpp).
#include "device/packets.hpp"

namespace ps {

namespace {

Frame finish(std::array<std::uint8_t, PUPPET_MAX_PACKET>& packet, std::size_t body) {
  Frame frame(PUPPET_MAX_FRAME);
  frame.resize(puppet_frame_packet(packet.data(), body, frame.data()));
  return frame;
}

}  // namespace

std::optional<puppet_hello> DevicePacket::hello() const {
  if (type != PUPPET_HELLO || body_length != PUPPET_HELLO_BODY) return std::nullopt;
  puppet_hello h{};
  puppet_get_hello_body(body.data(), &h);
  return h;
}

std::optional<puppet_sample> DevicePacket::sample() const {
  if (type != PUPPET_SAMPLE || body_length != PUPPET_SAMPLE_BODY) return std::nullopt;
  puppet_sample s{};
  puppet_get_sample_body(body.data(), &s);
  return s;
}

std::optional<std::pair<std::uint8_t, std::uint8_t>> DevicePacket::ack() const {
  if (type != PUPPET_ACK || body_length != PUPPET_ACK_BODY) return std::nullopt;
  return std::pair{body[0], body[1]};
}

std::optional<std::uint16_t> DevicePacket::rate_hz() const {
  if (type != PUPPET_CMD_SET_RATE || body_length != 2) return std::nullopt;
  return puppet_get_u16(body.data());
}

Frame encode_hello(std::uint16_t sequence, const puppet_hello& hello) {
  std::array<std::uint8_t, PUPPET_MAX_PACKET> packet{};
  puppet_put_header(packet.data(), PUPPET_HELLO, sequence);
  puppet_put_hello_body(packet.data() + PUPPET_HEADER, &hello);
  return finish(packet, PUPPET_HELLO_BODY);
}

Frame encode_sample(std::uint16_t sequence, const puppet_sample& sample) {
  std::array<std::uint8_t, PUPPET_MAX_PACKET> packet{};
  puppet_put_header(packet.data(), PUPPET_SAMPLE, sequence);
  puppet_put_sample_body(packet.data() + PUPPET_HEADER, &sample);
  return finish(packet, PUPPET_SAMPLE_BODY);
}

Frame encode_ack(std::uint16_t command_sequence, std::uint8_t command, std::uint8_t status) {
  std::array<std::uint8_t, PUPPET_MAX_PACKET> packet{};
  puppet_put_header(packet.data(), PUPPET_ACK, command_sequence);
  packet[PUPPET_HEADER] = command;
  packet[PUPPET_HEADER + 1] = status;
  return finish(packet, PUPPET_ACK_BODY);
}

Frame encode_command(std::uint8_t type, std::uint16_t sequence, std::uint16_t rate_hz) {
  std::array<std::uint8_t, PUPPET_MAX_PACKET> packet{};
  puppet_put_header(packet.data(), type, sequence);
  std::size_t body = 0;
  if (type == PUPPET_CMD_SET_RATE) {
    puppet_put_u16(packet.data() + PUPPET_HEADER, rate_hz);
    body = 2;
  }
  // A leading delimiter ends whatever the line held before (a half-sent frame, noise),
  // so the command is never glued onto it; the firmware skips the empty frame.
  Frame frame = finish(packet, body);
  frame.insert(frame.begin(), 0);
  return frame;
}

std::string hello_name(const puppet_hello& hello) {
  std::string name;
  for (char c : hello.name) {
    if (c == '\0') break;
    name += (c >= 0x20 && c < 0x7f) ? c : '?';
  }
  return name;
}

const char* packet_type_name(std::uint8_t type) {
  switch (type) {
    case PUPPET_HELLO: return "HELLO";
    case PUPPET_SAMPLE: return "SAMPLE";
    case PUPPET_ACK: return "ACK";
    case PUPPET_CMD_START: return "START";
    case PUPPET_CMD_STOP: return "STOP";
    case PUPPET_CMD_SET_RATE: return "SET_RATE";
    case PUPPET_CMD_IDENTIFY: return "IDENTIFY";
    default: return "unknown";
  }
}

}  // namespace ps
