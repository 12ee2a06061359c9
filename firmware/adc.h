/* Interrupt-driven ADC bursts: every pot on A0..A13, 16 conversions summed each.
 *
 * A burst converts channel 0 sixteen times, then channel 1, and so on; the ADC
 * interrupt adds each result and starts the next conversion, so the main loop is free
 * (it reads the IMU meanwhile). The first conversion after each channel switch is
 * thrown away: it still carries charge from the previous channel's sample-and-hold. */
#ifndef FIRMWARE_ADC_H
#define FIRMWARE_ADC_H

#include <stdint.h>

#define ADC_CHANNELS 14u
#define ADC_OVERSAMPLING 16u

void adc_init(void);
/* Picks the ADC clock for a sampling rate (see adc.c). Only between bursts. */
void adc_set_rate(uint16_t rate_hz);
/* Starts a burst; returns 0 when the previous one has not finished. */
uint8_t adc_start_burst(void);
/* 1 once the burst is complete and its results may be read. */
uint8_t adc_done(void);
/* The burst's sums (0..16368), channel i = analog pin Ai; and whether any single
 * conversion read 0 or 1023 (a pot at its end stop or a broken wire). */
void adc_results(uint16_t sums[ADC_CHANNELS], uint8_t* saturated);

#endif
