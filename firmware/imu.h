/* The torso's orientation sensor: a Bosch BNO055 on the TWI (I2C) bus at 0x28.
 *
 * Every bus wait is bounded (a missing or hung sensor costs at most about a
 * millisecond per sample), so a sensor that stops answering turns into an error flag
 * on the samples and never stalls the sampling loop. */
#ifndef FIRMWARE_IMU_H
#define FIRMWARE_IMU_H

#include <stdint.h>

#define IMU_ADDRESS 0x28u
#define IMU_CHIP_ID 0xA0u

/* Looks for the sensor for up to about `wait_ms` (it needs 650 ms after power-up)
 * and puts it in NDOF fusion mode. Returns 1 when it answered. */
uint8_t imu_init(uint16_t wait_ms);
/* Reads the quaternion (w, x, y, z in 1/16384), turned into the spec's world frame
 * (+Y up; see imu_to_spec_world). Returns 1 when the read worked and the value is
 * usable; otherwise leaves `quat` untouched. */
uint8_t imu_read_quaternion(int16_t quat[4]);
/* The BNO055's quaternion (world +Z up) as one in the spec's world (+Y up). */
void imu_to_spec_world(const int16_t bno055[4], int16_t spec[4]);

#endif
