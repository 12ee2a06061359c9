// simavr glue for SimulatedPuppet: the MCU, the UART capture and feed, the ADC inputs
// and a BNO055 register file behind the TWI master.
#include "firmware/simulated_puppet.hpp"

#include <avr_adc.h>
#include <avr_twi.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_cycle_timers.h>
#include <sim_elf.h>
#include <sim_io.h>
#include <sim_irq.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "device/puppet_protocol.h"

// simavr 1.6's avr_terminate() does not free the IRQ tables and hooks its cores
// allocate (about 5 kB per simulated board); LeakSanitizer is told about those two
// allocation sites only, so leaks in the bench itself are still reported.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:avr_init_irq\nleak:avr_irq_register_notify\n";
}

namespace puppetsearch::firmware_test {

namespace {
constexpr uint32_t kFrequency = 16'000'000;
constexpr uint8_t kImuAddress = 0x28;
// One byte at 115200 baud 8N1 is 86.8 us; the feed leaves a little slack.
constexpr avr_cycle_count_t kCyclesPerRxByte = kFrequency / 11'000;
// The mega2560 core's mux indices for ADC8..ADC15 (MUX5 set).
constexpr unsigned kHighMuxBase = 32;
}  // namespace

uint16_t Packet::sequence() const { return puppet_get_u16(bytes.data() + 1); }

std::vector<Packet> of_type(const std::vector<Packet>& packets, uint8_t type) {
  std::vector<Packet> out;
  for (const Packet& p : packets) {
    if (p.type() == type) out.push_back(p);
  }
  return out;
}

std::vector<puppet_sample> samples_in(const std::vector<Packet>& packets) {
  std::vector<puppet_sample> out;
  for (const Packet& p : of_type(packets, PUPPET_SAMPLE)) {
    puppet_sample s;
    puppet_get_sample_body(p.body(), &s);
    out.push_back(s);
  }
  return out;
}

std::vector<puppet_hello> hellos_in(const std::vector<Packet>& packets) {
  std::vector<puppet_hello> out;
  for (const Packet& p : of_type(packets, PUPPET_HELLO)) {
    puppet_hello h;
    puppet_get_hello_body(p.body(), &h);
    out.push_back(h);
  }
  return out;
}

std::vector<Ack> acks_in(const std::vector<Packet>& packets) {
  std::vector<Ack> out;
  for (const Packet& p : of_type(packets, PUPPET_ACK)) out.push_back({p.sequence(), p.body()[0], p.body()[1]});
  return out;
}

struct SimulatedPuppet::Sim {
  avr_t* avr = nullptr;
  avr_adc_t* adc = nullptr;
  avr_irq_t* twi_input = nullptr;
  avr_twi_t* twi = nullptr;
  bool twi_address_write = false;  // the last master step sent SLA+W
  avr_regbit_t twint{};            // where the TWI's TWINT flag really is
  avr_io_write_t twcr_write = nullptr;  // simavr's own TWCR handler
  void* twcr_param = nullptr;
  avr_irq_t* uart_input = nullptr;
  // BNO055
  bool imu_attached = false;
  bool imu_selected = false;
  bool imu_expect_pointer = false;
  uint8_t imu_pointer = 0;
  std::array<uint8_t, 128> imu_registers{};
  // host -> device
  std::deque<uint8_t> rx_queue;
  bool rx_timer_armed = false;
  // CPU load
  avr_cycle_count_t sleeping_cycles = 0;
  avr_cycle_count_t meter_start = 0;
};

struct SimCallbacks {
  static void uart_output(avr_irq_t*, uint32_t value, void* param) {
    auto* self = static_cast<SimulatedPuppet*>(param);
    // Decoded by the host library's own decoder, as the host driver does.
    const auto byte = static_cast<uint8_t>(value);
    self->decoder_.feed(std::span<const uint8_t>(&byte, 1), [self](const ps::DevicePacket& p) {
      Packet packet;
      packet.bytes.resize(PUPPET_HEADER + p.body_length + PUPPET_CRC);
      puppet_put_header(packet.bytes.data(), p.type, p.sequence);
      std::copy_n(p.body.begin(), p.body_length, packet.bytes.begin() + PUPPET_HEADER);
      const size_t length = PUPPET_HEADER + p.body_length;
      puppet_put_u16(packet.bytes.data() + length, puppet_crc16(packet.bytes.data(), length));
      packet.time_s = self->now_s();
      self->packets_.push_back(std::move(packet));
    });
    self->bad_frames_ = static_cast<int>(self->decoder_.stats().bad_frames);
  }

  static avr_cycle_count_t feed_rx(avr_t*, avr_cycle_count_t when, void* param) {
    auto* sim = static_cast<SimulatedPuppet::Sim*>(param);
    if (sim->rx_queue.empty()) {
      sim->rx_timer_armed = false;
      return 0;
    }
    uint8_t byte = sim->rx_queue.front();
    sim->rx_queue.pop_front();
    avr_raise_irq(sim->uart_input, byte);
    return when + kCyclesPerRxByte;
  }

  // The TWI master's messages (simavr's avr_twi.c): the slave answers each one at
  // once by raising the master's input IRQ.
  static void twi_output(avr_irq_t*, uint32_t value, void* param) {
    auto* sim = static_cast<SimulatedPuppet::Sim*>(param);
    avr_twi_msg_irq_t msg;
    msg.u.v = value;
    const uint8_t cond = static_cast<uint8_t>(msg.u.twi.msg);
    const uint8_t addr = static_cast<uint8_t>(msg.u.twi.addr);
    if (cond & TWI_COND_STOP) {
      sim->imu_selected = false;
    }
    sim->twi_address_write = (cond & TWI_COND_START) && !(addr & 1u);
    if (cond & TWI_COND_START) {
      sim->imu_selected = sim->imu_attached && (addr >> 1) == kImuAddress;
      sim->imu_expect_pointer = !(addr & 1u);
      if (sim->imu_selected) {
        avr_raise_irq(sim->twi_input, avr_twi_irq_msg(TWI_COND_ACK, addr, 1));
      }
      return;
    }
    if (!sim->imu_selected) return;
    if (cond & TWI_COND_WRITE) {
      uint8_t data = static_cast<uint8_t>(msg.u.twi.data);
      if (sim->imu_expect_pointer) {
        sim->imu_pointer = data & 0x7Fu;
        sim->imu_expect_pointer = false;
      } else {
        sim->imu_registers[sim->imu_pointer] = data;
        sim->imu_pointer = (sim->imu_pointer + 1u) & 0x7Fu;
      }
      avr_raise_irq(sim->twi_input, avr_twi_irq_msg(TWI_COND_ACK, addr, 1));
    } else if (cond & TWI_COND_READ) {
      uint8_t reg = sim->imu_pointer;
      uint8_t data = sim->imu_registers[reg];
      // Fused data reads as zero unless the sensor is in a fusion mode (NDOF).
      if (reg >= 0x20 && reg < 0x28 && sim->imu_registers[0x3D] != 0x0C) data = 0;
      sim->imu_pointer = (reg + 1u) & 0x7Fu;
      avr_raise_irq(sim->twi_input, avr_twi_irq_msg(TWI_COND_READ, addr, data));
    }
  }

  // Writing TWCR with TWINT set starts a TWI step and clears TWINT until the step
  // ends; simavr 1.6 leaves it set when the TWI interrupt is not enabled, so a polling
  // master would see every step end at once. The bench runs simavr's handler, then
  // clears the flag; the step's end (a cycle timer, even a 0-cycle one) sets it again.
  static void twcr_write(avr_t* avr, avr_io_addr_t addr, uint8_t v, void* param) {
    auto* sim = static_cast<SimulatedPuppet::Sim*>(param);
    sim->twcr_write(avr, addr, v, sim->twcr_param);
    if (v & (1u << sim->twint.bit)) avr_regbit_clear(avr, sim->twint);
  }

  // simavr 1.6 reports SLA+W as a data byte (0x28 ACK / 0x30 NACK); a real TWI says
  // 0x18 / 0x20, which is what the firmware (rightly) expects.
  static void twi_status(avr_irq_t*, uint32_t value, void* param) {
    auto* sim = static_cast<SimulatedPuppet::Sim*>(param);
    if (!sim->twi_address_write) return;
    sim->twi_address_write = false;
    uint8_t& twsr = sim->avr->data[sim->twi->r_twsr];
    if (value == 0x28) twsr = static_cast<uint8_t>((twsr & 0x07u) | 0x18u);
    if (value == 0x30) twsr = static_cast<uint8_t>((twsr & 0x07u) | 0x20u);
  }

  // simavr's own sleep callback waits in real time; the bench only counts the cycles
  // the core is about to skip.
  static void no_sleep(avr_t* avr, avr_cycle_count_t how_long) {
    static_cast<SimulatedPuppet::Sim*>(avr->custom.data)->sleeping_cycles += how_long + 1;
  }
};

SimulatedPuppet::SimulatedPuppet(const std::string& elf_path, bool imu_attached)
    : sim_(std::make_unique<Sim>()) {
  sim_->imu_attached = imu_attached;
  sim_->imu_registers[0x00] = 0xA0;  // CHIP_ID
  sim_->imu_registers[0x01] = 0xFB;  // ACC_ID
  sim_->imu_registers[0x02] = 0x32;  // MAG_ID
  sim_->imu_registers[0x03] = 0x0F;  // GYR_ID
  set_imu_quaternion({16384, 0, 0, 0});

  elf_firmware_t firmware;
  std::memset(&firmware, 0, sizeof firmware);
  if (elf_read_firmware(elf_path.c_str(), &firmware) != 0) {
    throw std::runtime_error("cannot read the firmware " + elf_path);
  }
  sim_->avr = avr_make_mcu_by_name("atmega2560");
  if (!sim_->avr) throw std::runtime_error("simavr has no atmega2560 core");
  avr_t* avr = sim_->avr;
  avr_init(avr);
  avr->log = LOG_NONE;
  std::strcpy(firmware.mmcu, "atmega2560");
  firmware.frequency = kFrequency;
  firmware.vcc = firmware.avcc = firmware.aref = kAvccMillivolts;
  avr_load_firmware(avr, &firmware);
  std::free(firmware.flash);
  std::free(firmware.eeprom);
#if ELF_SYMBOLS
  for (uint32_t i = 0; i < firmware.symbolcount; ++i) std::free(firmware.symbol[i]);
  std::free(firmware.symbol);
#endif
  avr->custom.data = sim_.get();
  avr->sleep = &SimCallbacks::no_sleep;

  uint32_t flags = 0;  // no console echo, no polling sleeps
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          &SimCallbacks::uart_output, this);
  sim_->uart_input = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT),
                          &SimCallbacks::twi_output, sim_.get());
  sim_->twi_input = avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_STATUS),
                          &SimCallbacks::twi_status, sim_.get());

  for (avr_io_t* io = avr->io_port; io; io = io->next) {
    if (std::strcmp(io->kind, "adc") == 0) sim_->adc = reinterpret_cast<avr_adc_t*>(io);
    if (std::strcmp(io->kind, "twi") == 0) sim_->twi = reinterpret_cast<avr_twi_t*>(io);
  }
  if (!sim_->adc || !sim_->twi) throw std::runtime_error("simavr's atmega2560 lacks its ADC or TWI");
  sim_->twint = sim_->twi->twi.raised;
  auto& twcr = avr->io[AVR_DATA_TO_IO(sim_->twi->r_twcr)].w;
  sim_->twcr_write = twcr.c;
  sim_->twcr_param = twcr.param;
  twcr.c = &SimCallbacks::twcr_write;
  twcr.param = sim_.get();
  for (unsigned pot = 0; pot < PUPPET_POT_COUNT; ++pot) set_pot_millivolts(pot, 2500);
}

SimulatedPuppet::~SimulatedPuppet() {
  if (sim_ && sim_->avr) {
    avr_terminate(sim_->avr);
    std::free(sim_->avr);
  }
}

void SimulatedPuppet::set_pot_millivolts(unsigned pot, uint32_t millivolts) {
  if (pot >= PUPPET_POT_COUNT) throw std::out_of_range("no such pot");
  if (pot < 8) {
    avr_raise_irq(avr_io_getirq(sim_->avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + pot), millivolts);
    return;
  }
  // simavr 1.6 keeps only ADC0..7's input voltages (adc_values[8]); for A8..A13 the
  // bench turns the channel's mux entry into a fixed "reference" input of the wanted
  // voltage, which the ADC converts against AVCC like any pin.
  avr_adc_mux_t& mux = sim_->adc->muxmode[kHighMuxBase + pot - 8];
  mux.kind = ADC_MUX_REF;
  mux.src = millivolts & 0x1FFFu;
}

void SimulatedPuppet::set_imu_attached(bool attached) { sim_->imu_attached = attached; }

// The simulated TWI ends each step by raising TWINT; pointing that flag at a reserved
// I/O address (0x1FF, below the ATmega2560's RAM at 0x200) keeps every step pending,
// as a bus held low would.
void SimulatedPuppet::set_imu_hangs_bus(bool hangs) {
  avr_regbit_t& raised = sim_->twi->twi.raised;
  if (hangs) {
    raised.reg = 0x1FF;
  } else {
    raised = sim_->twint;
  }
}

void SimulatedPuppet::set_imu_quaternion(const std::array<int16_t, 4>& quat) {
  for (unsigned i = 0; i < 4; ++i) {
    auto v = static_cast<uint16_t>(quat[i]);
    sim_->imu_registers[0x20 + 2 * i] = static_cast<uint8_t>(v & 0xFFu);
    sim_->imu_registers[0x21 + 2 * i] = static_cast<uint8_t>(v >> 8);
  }
}

uint8_t SimulatedPuppet::imu_mode() const { return sim_->imu_registers[0x3D]; }

void SimulatedPuppet::set_imu_mode(uint8_t mode) { sim_->imu_registers[0x3D] = mode; }

void SimulatedPuppet::send_bytes(const std::vector<uint8_t>& bytes) {
  sim_->rx_queue.insert(sim_->rx_queue.end(), bytes.begin(), bytes.end());
  if (!sim_->rx_timer_armed && !sim_->rx_queue.empty()) {
    sim_->rx_timer_armed = true;
    avr_cycle_timer_register(sim_->avr, kCyclesPerRxByte, &SimCallbacks::feed_rx, sim_.get());
  }
}

void SimulatedPuppet::send_command(uint8_t type, uint16_t sequence,
                                   const std::vector<uint8_t>& body) {
  // Well-formed commands go through the host library's encoder, as the driver sends them.
  if (puppet_body_length(type) == static_cast<int>(body.size()) && type >= PUPPET_CMD_START) {
    const std::uint16_t rate = body.size() == 2 ? puppet_get_u16(body.data()) : 0;
    const ps::Frame frame = ps::encode_command(type, sequence, rate);
    send_bytes(std::vector<uint8_t>(frame.begin(), frame.end()));
    return;
  }
  std::vector<uint8_t> packet(PUPPET_HEADER + body.size() + PUPPET_CRC);
  puppet_put_header(packet.data(), type, sequence);
  std::copy(body.begin(), body.end(), packet.begin() + PUPPET_HEADER);
  std::vector<uint8_t> frame(packet.size() + packet.size() / 254 + 2);
  frame.resize(puppet_frame_packet(packet.data(), body.size(), frame.data()));
  send_bytes(frame);
}

void SimulatedPuppet::run_for(double seconds) {
  avr_t* avr = sim_->avr;
  const auto end = avr->cycle + static_cast<avr_cycle_count_t>(seconds * kFrequency);
  while (avr->cycle < end) {
    int state = avr_run(avr);
    if (state == cpu_Done || state == cpu_Crashed) {
      throw std::runtime_error("the firmware stopped (state " + std::to_string(state) + ")");
    }
  }
}

bool SimulatedPuppet::run_until_packet(uint8_t type, double timeout_s) {
  const double end = now_s() + timeout_s;
  while (now_s() < end) {
    const size_t seen = packets_.size();
    run_for(0.001);
    for (size_t i = seen; i < packets_.size(); ++i) {
      if (packets_[i].type() == type) return true;
    }
  }
  return false;
}

double SimulatedPuppet::now_s() const {
  return static_cast<double>(sim_->avr->cycle) / kFrequency;
}

std::vector<Packet> SimulatedPuppet::take_packets() {
  std::vector<Packet> out;
  out.swap(packets_);
  return out;
}

double SimulatedPuppet::awake_fraction() const {
  const avr_cycle_count_t total = sim_->avr->cycle - sim_->meter_start;
  if (total == 0) return 0;
  return 1.0 - static_cast<double>(sim_->sleeping_cycles) / static_cast<double>(total);
}

void SimulatedPuppet::reset_load_meter() {
  sim_->meter_start = sim_->avr->cycle;
  sim_->sleeping_cycles = 0;
}

}  // namespace puppetsearch::firmware_test
