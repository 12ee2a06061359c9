/* BNO055 over polled, time-bounded TWI transfers (see imu.h). */
#include "imu.h"

#include <avr/io.h>
#include <util/delay.h>

#define REG_CHIP_ID 0x00u
#define REG_QUATERNION 0x20u /* w, x, y, z, each LSB first: 0x20..0x27 */
#define REG_OPR_MODE 0x3Du
#define REG_PWR_MODE 0x3Eu
#define REG_PAGE_ID 0x07u
#define MODE_CONFIG 0x00u
#define MODE_NDOF 0x0Cu

/* TWI status codes (TWSR & 0xF8). */
#define TW_START 0x08u
#define TW_REP_START 0x10u
#define TW_MT_SLA_ACK 0x18u
#define TW_MT_DATA_ACK 0x28u
#define TW_MR_SLA_ACK 0x40u
#define TW_MR_DATA_ACK 0x50u
#define TW_MR_DATA_NACK 0x58u

/* A byte at 400 kHz takes 22.5 us; the BNO055 may stretch the clock for a while. A
 * wait loop is at least 5 cycles, so 3200 turns bound one step to >= 1 ms. */
#define TWI_SPIN_LIMIT 3200u

static uint8_t fusion_failures;

static void twi_reset(void) {
  TWCR = 0; /* drops a stuck transfer and frees the bus */
  TWSR = 0; /* prescaler 1 */
  TWBR = (uint8_t)((F_CPU / 400000ul - 16u) / 2u); /* 400 kHz: (16 MHz / 400k - 16) / 2 = 12 */
  TWCR = _BV(TWEN);
}

/* Starts a TWI step and waits (bounded) for it; returns the status or 0 on timeout. */
static uint8_t twi_step(uint8_t control) {
  TWCR = (uint8_t)(control | _BV(TWINT) | _BV(TWEN));
  for (uint16_t n = 0; !(TWCR & _BV(TWINT)); ++n) {
    if (n == TWI_SPIN_LIMIT) return 0;
  }
  return (uint8_t)(TWSR & 0xF8u);
}

static void twi_stop(void) {
  TWCR = (uint8_t)(_BV(TWINT) | _BV(TWEN) | _BV(TWSTO));
  for (uint16_t n = 0; (TWCR & _BV(TWSTO)) && n < TWI_SPIN_LIMIT; ++n) {
  }
}

static uint8_t twi_fail(void) {
  twi_stop();
  twi_reset();
  return 0;
}

/* START, address + write, register number. */
static uint8_t twi_begin(uint8_t reg) {
  uint8_t s = twi_step(_BV(TWSTA));
  if (s != TW_START && s != TW_REP_START) return 0;
  TWDR = (uint8_t)(IMU_ADDRESS << 1);
  if (twi_step(0) != TW_MT_SLA_ACK) return 0;
  TWDR = reg;
  return twi_step(0) == TW_MT_DATA_ACK;
}

static uint8_t imu_write(uint8_t reg, uint8_t value) {
  if (!twi_begin(reg)) return twi_fail();
  TWDR = value;
  if (twi_step(0) != TW_MT_DATA_ACK) return twi_fail();
  twi_stop();
  return 1;
}

static uint8_t imu_read(uint8_t reg, uint8_t* out, uint8_t length) {
  if (!twi_begin(reg)) return twi_fail();
  if (twi_step(_BV(TWSTA)) != TW_REP_START) return twi_fail();
  TWDR = (uint8_t)((IMU_ADDRESS << 1) | 1u);
  if (twi_step(0) != TW_MR_SLA_ACK) return twi_fail();
  for (uint8_t i = 0; i < length; ++i) {
    uint8_t last = (uint8_t)(i + 1u == length);
    uint8_t s = twi_step(last ? 0 : _BV(TWEA)); /* ACK all but the last byte */
    if (s != (last ? TW_MR_DATA_NACK : TW_MR_DATA_ACK)) return twi_fail();
    out[i] = TWDR;
  }
  twi_stop();
  return 1;
}

static uint8_t set_fusion_mode(void) {
  /* Datasheet: 19 ms to enter CONFIG, 7 ms to leave it. */
  if (!imu_write(REG_OPR_MODE, MODE_CONFIG)) return 0;
  _delay_ms(20);
  if (!imu_write(REG_PAGE_ID, 0) || !imu_write(REG_PWR_MODE, 0)) return 0;
  if (!imu_write(REG_OPR_MODE, MODE_NDOF)) return 0;
  _delay_ms(8);
  return 1;
}

uint8_t imu_init(uint16_t wait_ms) {
  twi_reset();
  for (uint16_t waited = 0;; waited = (uint16_t)(waited + 10u)) {
    uint8_t id = 0;
    if (imu_read(REG_CHIP_ID, &id, 1) && id == IMU_CHIP_ID) break;
    if (waited >= wait_ms) return 0;
    _delay_ms(10);
  }
  fusion_failures = 0;
  return set_fusion_mode();
}

uint8_t imu_read_quaternion(int16_t quat[4]) {
  uint8_t raw[8];
  if (!imu_read(REG_QUATERNION, raw, sizeof raw)) return 0;
  uint8_t nonzero = 0;
  for (uint8_t i = 0; i < 8; ++i) nonzero |= raw[i];
  if (!nonzero) {
    /* An all-zero quaternion means the sensor is not fusing (it reset and came back
     * in CONFIG mode): ask for NDOF again now and then, not at every sample. */
    if (++fusion_failures >= 64u) {
      fusion_failures = 0;
      imu_write(REG_OPR_MODE, MODE_NDOF);
    }
    return 0;
  }
  fusion_failures = 0;
  int16_t q[4];
  for (uint8_t i = 0; i < 4; ++i) {
    q[i] = (int16_t)((uint16_t)raw[2 * i] | (uint16_t)((uint16_t)raw[2 * i + 1] << 8));
  }
  imu_to_spec_world(q, quat);
  return 1;
}

/* c * v for c = cos 45 deg = 46341 / 65536, rounded, clamped to int16. */
static int16_t times_half_sqrt2(int32_t v) {
  if (v > 46340l) return 32767; /* only a sensor's non-unit garbage gets here */
  if (v < -46340l) return -32767;
  return (int16_t)((v * 46341l + 32768l) >> 16);
}

/* The BNO055's fused quaternion turns sensor vectors into its own world frame, whose
 * +Z points up (against gravity). The protocol's world is the spec's, +Y up. The fixed
 * change W = Rx(-90 deg) = (c, -c, 0, 0), c = cos 45 deg, takes the BNO055's +Z to +Y,
 * and W * q is, written out: w' = c(w + x), x' = c(x - w), y' = c(y + z), z' = c(z - y).
 * How the sensor sits in the torso is the host calibration's orientation offset. */
void imu_to_spec_world(const int16_t q[4], int16_t out[4]) {
  out[0] = times_half_sqrt2((int32_t)q[0] + q[1]);
  out[1] = times_half_sqrt2((int32_t)q[1] - q[0]);
  out[2] = times_half_sqrt2((int32_t)q[2] + q[3]);
  out[3] = times_half_sqrt2((int32_t)q[3] - q[2]);
}
