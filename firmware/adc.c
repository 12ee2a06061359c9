/* The ADC burst state machine (see adc.h) and the choice of ADC clock. */
#include "adc.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

static volatile uint16_t sums[ADC_CHANNELS];
static volatile uint8_t saturated;
static volatile uint8_t busy;
static uint8_t channel, count, discard;
static uint16_t sum;
static uint8_t prescaler_bits = _BV(ADPS2) | _BV(ADPS1); /* clk / 64 */

/* AVCC (the pots' supply) as reference, so readings are ratiometric: the pot's wiper
 * gives the same code whatever the USB voltage is. A8..A15 need MUX5 in ADCSRB. */
static inline __attribute__((always_inline)) void select_channel(uint8_t c) {
  ADMUX = (uint8_t)(_BV(REFS0) | (c & 7u));
  if (c & 8u) {
    ADCSRB |= _BV(MUX5);
  } else {
    ADCSRB &= (uint8_t)~_BV(MUX5);
  }
}

void adc_init(void) {
  DIDR0 = 0xFFu; /* no digital input buffers on A0..A7 and A8..A13: less noise */
  DIDR2 = 0x3Fu;
  ADCSRB = 0;
  select_channel(0);
  ADCSRA = (uint8_t)(_BV(ADEN) | prescaler_bits);
}

/* One burst is 14 channels x (16 + 1 discarded) conversions x 13 ADC clocks = 3094
 * ADC clocks, plus about 3 us of interrupt latency per conversion (0.7 ms). The
 * slowest clock whose burst fits in the period with room for the frame is the most
 * accurate (the datasheet's full accuracy is at 50..200 kHz, and it is still close
 * at 250 kHz; 1 MHz loses about a bit, which the oversampling partly wins back):
 *   <= 30 Hz: 125 kHz (24.8 ms)   <= 60 Hz: 250 kHz (12.4 ms of 16.7)
 *   <= 120 Hz: 500 kHz (6.2 ms of 8.3)   <= 200 Hz: 1 MHz (3.1 ms of 5). */
void adc_set_rate(uint16_t rate_hz) {
  uint8_t bits;
  if (rate_hz <= 30u) {
    bits = _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);
  } else if (rate_hz <= 60u) {
    bits = _BV(ADPS2) | _BV(ADPS1);
  } else if (rate_hz <= 120u) {
    bits = _BV(ADPS2) | _BV(ADPS0);
  } else {
    bits = _BV(ADPS2);
  }
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    prescaler_bits = bits;
    if (!busy) ADCSRA = (uint8_t)(_BV(ADEN) | bits);
  }
}

uint8_t adc_start_burst(void) {
  if (busy) return 0;
  busy = 1;
  channel = 0;
  count = 0;
  sum = 0;
  discard = 1;
  saturated = 0;
  select_channel(0);
  ADCSRA = (uint8_t)(_BV(ADEN) | _BV(ADSC) | _BV(ADIF) | _BV(ADIE) | prescaler_bits);
  return 1;
}

uint8_t adc_done(void) { return !busy; }

void adc_results(uint16_t out[ADC_CHANNELS], uint8_t* any_saturated) {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    for (uint8_t i = 0; i < ADC_CHANNELS; ++i) out[i] = sums[i];
    *any_saturated = saturated;
  }
}

/* Add, maybe switch channel, start the next: about 50 cycles with no calls (a call
 * would make the handler save every call-clobbered register). */
ISR(ADC_vect) {
  uint16_t value = ADC;
  if (discard) {
    discard = 0;
  } else {
    sum = (uint16_t)(sum + value);
    if (value == 0 || value >= 1023u) saturated = 1;
    if (++count == ADC_OVERSAMPLING) {
      sums[channel] = sum;
      sum = 0;
      count = 0;
      discard = 1;
      if (++channel == ADC_CHANNELS) {
        ADCSRA = (uint8_t)(_BV(ADEN) | _BV(ADIF) | prescaler_bits); /* interrupt off */
        busy = 0;
        return;
      }
      select_channel(channel);
    }
  }
  ADCSRA |= _BV(ADSC);
}
