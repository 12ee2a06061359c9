/* The puppet's firmware for an Arduino Mega 2560: samples 14 joint pots and a BNO055
 * orientation sensor at a steady rate and streams them to the host in the frames of
 * device/puppet_protocol.h; answers the host's START, STOP, SET_RATE and IDENTIFY.
 *
 * Timing: Timer1 fires at each deadline and starts an ADC burst at once (adc.c), so
 * the sampling instant does not depend on what the main loop is doing. The main loop
 * then reads the IMU over TWI while the ADC interrupt works through the pots, waits
 * for the burst, and queues the frame for the UART interrupt. Between events the CPU
 * sleeps in idle mode. Interrupt handlers only count, store or start hardware. */
#include <avr/eeprom.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <util/atomic.h>

#include "adc.h"
#include "clock.h"
#include "device/puppet_protocol.h"
#include "imu.h"
#include "uart.h"

#define FIRMWARE_MAJOR 1u
#define FIRMWARE_MINOR 0u
#define FIRMWARE_PATCH 0u
#define DEVICE_NAME "puppet-mega2560"
/* The board's identity lives in EEPROM (0xFFFFFFFF when never set, see
 * docs/hardware.md for writing one with avrdude). */
#define EEPROM_DEVICE_ID ((uint32_t*)0)
/* The BNO055 needs 650 ms after power-up; a DTR reset does not reset it. */
#define IMU_WAIT_MS 700u

/* The spec's pot order (puppet_protocol.h) is the analog pin order: pot i on Ai. */
#if PUPPET_POT_COUNT != ADC_CHANNELS
#error "one ADC channel per pot"
#endif

static uint16_t sequence;
static uint16_t rate_hz = PUPPET_DEFAULT_RATE_HZ;
static volatile uint8_t streaming = 1;
static uint8_t imu_present;
static volatile uint8_t burst_started;

void clock_on_deadline(void) {
  if (!streaming) return;
  if (clock_sample_due || !adc_start_burst()) {
    ++clock_missed; /* still busy with the last sample: this one is lost */
    return;
  }
  clock_sample_due = 1;
}

static void send_packet(uint8_t* packet, uint8_t body) {
  uint8_t frame[PUPPET_MAX_FRAME];
  uint8_t length = (uint8_t)puppet_frame_packet(packet, body, frame);
  uart_write(frame, length); /* a full buffer drops the frame; the host sees the gap */
}

static void send_hello(void) {
  uint8_t packet[PUPPET_MAX_PACKET];
  puppet_hello h;
  h.protocol_version = PUPPET_PROTOCOL_VERSION;
  h.firmware_version[0] = FIRMWARE_MAJOR;
  h.firmware_version[1] = FIRMWARE_MINOR;
  h.firmware_version[2] = FIRMWARE_PATCH;
  h.device_id = eeprom_read_dword(EEPROM_DEVICE_ID);
  h.pot_count = PUPPET_POT_COUNT;
  h.rate_hz = rate_hz;
  h.flags = (uint8_t)((imu_present ? PUPPET_FLAG_IMU_PRESENT : 0u) |
                      (streaming ? PUPPET_FLAG_STREAMING : 0u));
  const char* name = DEVICE_NAME;
  uint8_t i = 0;
  for (; i < PUPPET_NAME_LENGTH && name[i]; ++i) h.name[i] = name[i];
  for (; i < PUPPET_NAME_LENGTH; ++i) h.name[i] = 0;
  puppet_put_header(packet, PUPPET_HELLO, sequence++);
  puppet_put_hello_body(packet + PUPPET_HEADER, &h);
  send_packet(packet, PUPPET_HELLO_BODY);
}

/* ACK: the header carries the command's own sequence number (the echo), the body is
 * the command's type and the status. */
static void send_ack(uint16_t command_sequence, uint8_t command, uint8_t status) {
  uint8_t packet[PUPPET_HEADER + PUPPET_ACK_BODY + PUPPET_CRC];
  puppet_put_header(packet, PUPPET_ACK, command_sequence);
  packet[PUPPET_HEADER] = command;
  packet[PUPPET_HEADER + 1] = status;
  send_packet(packet, PUPPET_ACK_BODY);
}

static void send_sample(uint32_t time_us, const int16_t quat[4], uint8_t imu_ok) {
  uint8_t packet[PUPPET_MAX_PACKET];
  puppet_sample s;
  uint8_t saturated;
  adc_results(s.pots, &saturated);
  s.time_us = time_us;
  s.flags = (uint8_t)((imu_present ? PUPPET_FLAG_IMU_PRESENT : 0u) |
                      (imu_present && !imu_ok ? PUPPET_FLAG_IMU_ERROR : 0u) |
                      (saturated ? PUPPET_FLAG_ADC_SATURATED : 0u));
  for (uint8_t i = 0; i < 4; ++i) s.quat[i] = quat[i];
  uint8_t missed;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    missed = clock_missed;
    clock_missed = 0;
  }
  sequence = (uint16_t)(sequence + missed); /* lost samples show as a sequence gap */
  puppet_put_header(packet, PUPPET_SAMPLE, sequence++);
  puppet_put_sample_body(packet + PUPPET_HEADER, &s);
  send_packet(packet, PUPPET_SAMPLE_BODY);
}

static void set_streaming(uint8_t on) {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { streaming = on; }
}

/* Runs one well-formed packet from the host. */
static void run_command(const uint8_t* packet, uint8_t length) {
  uint8_t type = packet[0];
  uint16_t seq = puppet_get_u16(packet + 1);
  int body = puppet_body_length(type);
  uint8_t is_command = type == PUPPET_CMD_START || type == PUPPET_CMD_STOP ||
                       type == PUPPET_CMD_SET_RATE || type == PUPPET_CMD_IDENTIFY;
  if (!is_command) {
    send_ack(seq, type, PUPPET_ACK_UNKNOWN_COMMAND);
    return;
  }
  if (length != PUPPET_HEADER + (unsigned)body + PUPPET_CRC) {
    send_ack(seq, type, PUPPET_ACK_BAD_ARGUMENT);
    return;
  }
  switch (type) {
    case PUPPET_CMD_START:
      set_streaming(1);
      send_ack(seq, type, PUPPET_ACK_OK);
      break;
    case PUPPET_CMD_STOP:
      set_streaming(0);
      send_ack(seq, type, PUPPET_ACK_OK);
      break;
    case PUPPET_CMD_SET_RATE: {
      uint16_t rate = puppet_get_u16(packet + PUPPET_HEADER);
      if (rate < 1u || rate > PUPPET_MAX_RATE_HZ) {
        send_ack(seq, type, PUPPET_ACK_BAD_ARGUMENT);
        break;
      }
      rate_hz = rate;
      adc_set_rate(rate);
      clock_set_rate(rate);
      send_ack(seq, type, PUPPET_ACK_OK);
      break;
    }
    default: /* IDENTIFY */
      send_ack(seq, type, PUPPET_ACK_OK);
      send_hello();
      break;
  }
}

/* Collects received bytes into frames; a frame that is too long is garbage and is
 * skipped up to the next delimiter. */
static void poll_commands(void) {
  static uint8_t frame[PUPPET_MAX_FRAME];
  static uint8_t length, overlong;
  uint8_t byte;
  if (!uart_has_input()) return; /* the common case: woken by the ADC, not the host */
  if (uart_rx_overflowed()) overlong = 1; /* bytes were lost inside this frame */
  while (uart_read(&byte)) {
    if (byte != 0) {
      if (length < sizeof frame) {
        frame[length++] = byte;
      } else {
        overlong = 1;
      }
      continue;
    }
    uint8_t packet[PUPPET_MAX_PACKET];
    uint8_t n = overlong ? 0 : (uint8_t)puppet_cobs_decode(frame, length, packet, sizeof packet);
    length = 0;
    overlong = 0;
    /* The CRC is checked here rather than by puppet_packet_ok, which also rejects
     * unknown types: a sound packet of unknown type is answered UNKNOWN_COMMAND. */
    if (n < PUPPET_HEADER + PUPPET_CRC) continue;
    if (puppet_crc16(packet, n - PUPPET_CRC) != puppet_get_u16(packet + n - PUPPET_CRC)) continue;
    run_command(packet, n);
  }
}

int main(void) {
  uart_init();
  adc_init();
  adc_set_rate(rate_hz);
  sei();
  /* A lone delimiter ends whatever the bootloader left in the host's decoder. */
  static const uint8_t delimiter = 0;
  uart_write(&delimiter, 1);
  imu_present = imu_init(IMU_WAIT_MS);
  clock_init(rate_hz);
  send_hello();

  int16_t quat[4] = {0, 0, 0, 0};
  uint8_t imu_ok = 0, taking = 0;
  uint32_t time_us = 0;
  set_sleep_mode(SLEEP_MODE_IDLE);
  for (;;) {
    poll_commands();
    if (clock_sample_due && !taking) {
      time_us = clock_sample_time_us;
      taking = 1;
      /* The ADC burst runs meanwhile. */
      imu_ok = imu_present && imu_read_quaternion(quat);
    }
    if (taking && adc_done()) {
      send_sample(time_us, quat, imu_ok);
      taking = 0;
      ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { clock_sample_due = 0; }
    }
    /* Sleep until the next interrupt unless work is waiting; interrupts stay off
     * between the check and the sleep so that a wake-up cannot be missed. */
    cli();
    if ((clock_sample_due && !taking) || (taking && adc_done()) || uart_has_input()) {
      sei();
      continue;
    }
    sleep_enable();
    sei();
    sleep_cpu();
    sleep_disable();
  }
}
