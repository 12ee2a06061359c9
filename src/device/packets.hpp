// Building and reading the wire protocol's packets (puppet_protocol.h) on the host:
// whole frames for each packet type, and typed views of a decoded packet.
//
// The header leaves the ACK body's layout open (two bytes, "status 0 = done", "the
// device echoes the number in its ACK"). The host reads it as: the ACK's sequence
// field is the command's number, body[0] the command's type, body[1] the status.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "device/puppet_protocol.h"

namespace ps {

// One sound packet (COBS, length and CRC checked), without its CRC.
struct DevicePacket {
  std::uint8_t type = 0;
  std::uint16_t sequence = 0;
  std::uint8_t body_length = 0;
  std::array<std::uint8_t, PUPPET_MAX_BODY> body{};

  std::optional<puppet_hello> hello() const;    // when type is PUPPET_HELLO
  std::optional<puppet_sample> sample() const;  // when type is PUPPET_SAMPLE
  // ACK: the command type and status it answers.
  std::optional<std::pair<std::uint8_t, std::uint8_t>> ack() const;
  // SET_RATE: its rate in Hz.
  std::optional<std::uint16_t> rate_hz() const;
};

using Frame = std::vector<std::uint8_t>;  // COBS bytes and the trailing 0x00

Frame encode_hello(std::uint16_t sequence, const puppet_hello& hello);
Frame encode_sample(std::uint16_t sequence, const puppet_sample& sample);
Frame encode_ack(std::uint16_t command_sequence, std::uint8_t command, std::uint8_t status);
// START, STOP and IDENTIFY take no argument; SET_RATE takes the rate in Hz.
Frame encode_command(std::uint8_t type, std::uint16_t sequence, std::uint16_t rate_hz = 0);

// The name in a HELLO without its NUL padding (non-printable bytes as '?').
std::string hello_name(const puppet_hello& hello);
const char* packet_type_name(std::uint8_t type);

}  // namespace ps
