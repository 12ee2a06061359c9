// A test bench for the real puppet firmware: runs firmware/puppet.elf in simavr (an
// ATmega2560 at 16 MHz), drives the 14 pot voltages, plays a BNO055 on the TWI bus
// (or its absence), feeds host bytes into UART0 at line rate and decodes what the
// firmware sends with device/puppet_protocol.h.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "device/frame_decoder.hpp"
#include "device/packets.hpp"
#include "device/puppet_protocol.h"

namespace puppetsearch::firmware_test {

// One packet the firmware sent, decoded and checked (COBS, length, CRC).
struct Packet {
  double time_s = 0;            // simulated time at the frame's last byte
  std::vector<uint8_t> bytes;   // type, sequence, body, crc
  uint8_t type() const { return bytes[0]; }
  uint16_t sequence() const;
  const uint8_t* body() const { return bytes.data() + 3; }
};

// An ACK as the firmware sends it: the header echoes the command's sequence number,
// the body is the command's type and the status.
struct Ack {
  uint16_t sequence = 0;
  uint8_t command = 0;
  uint8_t status = 0;
};

std::vector<puppet_sample> samples_in(const std::vector<Packet>& packets);
std::vector<puppet_hello> hellos_in(const std::vector<Packet>& packets);
std::vector<Ack> acks_in(const std::vector<Packet>& packets);
// Packets of one type only (e.g. to read sequence numbers and arrival times).
std::vector<Packet> of_type(const std::vector<Packet>& packets, uint8_t type);

class SimulatedPuppet {
 public:
  // Loads the firmware; `imu_attached` says whether a BNO055 answers at 0x28.
  SimulatedPuppet(const std::string& elf_path, bool imu_attached);
  ~SimulatedPuppet();
  SimulatedPuppet(const SimulatedPuppet&) = delete;
  SimulatedPuppet& operator=(const SimulatedPuppet&) = delete;

  static constexpr uint32_t kAvccMillivolts = 5000;
  // Voltage on the pot's analog pin (pot i is on Ai), in millivolts.
  void set_pot_millivolts(unsigned pot, uint32_t millivolts);
  // Whether the emulated BNO055 answers on the bus (false: it NACKs, as if unplugged).
  void set_imu_attached(bool attached);
  // A sensor that holds the bus (SCL stretched for ever): no TWI step ever finishes.
  void set_imu_hangs_bus(bool hangs);
  // The BNO055's fused quaternion registers (w, x, y, z in 1/16384).
  void set_imu_quaternion(const std::array<int16_t, 4>& quat);
  // The operating mode the firmware last wrote to the BNO055 (0x0C = NDOF).
  uint8_t imu_mode() const;
  // Overwrites the BNO055's mode register, as a sensor that reset itself would.
  void set_imu_mode(uint8_t mode);

  // Queues raw bytes for the firmware's RX line; they arrive at 115200 baud.
  void send_bytes(const std::vector<uint8_t>& bytes);
  // Frames and queues a command packet (type, sequence, body).
  void send_command(uint8_t type, uint16_t sequence, const std::vector<uint8_t>& body = {});

  // Runs the simulation for `seconds` of simulated time.
  void run_for(double seconds);
  // Runs until a packet of `type` arrives (true) or `timeout_s` passes (false).
  bool run_until_packet(uint8_t type, double timeout_s);
  double now_s() const;

  // Packets received since the last call, oldest first.
  std::vector<Packet> take_packets();
  // Frames that ended in 0x00 but failed COBS, length or CRC checks (must stay 0).
  int bad_frames() const { return bad_frames_; }
  // Share of simulated cycles since the last reset_load_meter() (or since reset) in
  // which the CPU was awake, not in sleep mode: the firmware's CPU load.
  double awake_fraction() const;
  void reset_load_meter();

 private:
  struct Sim;
  std::unique_ptr<Sim> sim_;
  ps::FrameDecoder decoder_;
  std::vector<Packet> packets_;
  int bad_frames_ = 0;
  friend struct SimCallbacks;
};

}  // namespace puppetsearch::firmware_test
