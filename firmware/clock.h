/* The firmware's clock and sampling schedule, both on Timer1 (16-bit, 2 MHz).
 *
 * Timer1 runs free at F_CPU / 8 = 2 MHz (0.5 us per tick) and its overflow interrupt
 * extends it to 32 bits, so one counter gives the device timestamp in microseconds
 * and the sampling deadlines: samples and their time stamps can never drift apart.
 * The compare-A interrupt fires at the next deadline and only raises a flag. */
#ifndef FIRMWARE_CLOCK_H
#define FIRMWARE_CLOCK_H

#include <stdint.h>

/* Starts Timer1 and schedules the first sample one period from now. */
void clock_init(uint16_t rate_hz);
/* Changes the sampling rate; the next sample is one new period from now. */
void clock_set_rate(uint16_t rate_hz);
/* Microseconds since reset, wrapping after 2^32 us (71 minutes). */
uint32_t clock_micros(void);

/* Set by the compare interrupt at every deadline; the main loop clears it. */
extern volatile uint8_t clock_sample_due;
/* The device time of the last deadline, in microseconds. */
extern volatile uint32_t clock_sample_time_us;
/* Deadlines that came while the previous sample was still being taken. */
extern volatile uint8_t clock_missed;

/* Called from the compare interrupt at a deadline (defined in main.c): starts the
 * conversions, so that their start does not wait for the main loop. */
void clock_on_deadline(void);

#endif
