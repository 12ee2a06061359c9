/* Timer1: the microsecond clock and the sampling deadlines (see clock.h). */
#include "clock.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#define TICKS_PER_SECOND (F_CPU / 8ul)

volatile uint8_t clock_sample_due;
volatile uint32_t clock_sample_time_us;
volatile uint8_t clock_missed;

static volatile uint32_t overflows; /* Timer1 wraps every 32.768 ms */
/* The next deadline in 32-bit ticks, and the period as ticks + remainder / rate, so
 * that rates that do not divide 2 MHz (60 Hz: 33333 1/3 ticks) keep their mean. */
static uint32_t deadline;
static uint32_t period_ticks;
static uint16_t period_remainder, remainder_acc, rate;

/* Reads the extended counter; interrupts must be off. An overflow that happened but
 * whose interrupt has not yet run shows as TOV1 with a small count. */
static void read_ticks(uint32_t* high, uint16_t* low) {
  uint32_t h = overflows;
  uint16_t l = TCNT1;
  if ((TIFR1 & _BV(TOV1)) && l < 0x8000u) ++h;
  *high = h;
  *low = l;
}

static uint32_t ticks_now(void) {
  uint32_t h;
  uint16_t l;
  read_ticks(&h, &l);
  return (h << 16) | l;
}

static void set_period(uint16_t rate_hz) {
  rate = rate_hz;
  period_ticks = TICKS_PER_SECOND / rate_hz;
  period_remainder = (uint16_t)(TICKS_PER_SECOND % rate_hz);
  remainder_acc = 0;
  deadline = ticks_now() + period_ticks;
  OCR1A = (uint16_t)deadline;
}

void clock_init(uint16_t rate_hz) {
  TCCR1A = 0;
  TCCR1B = _BV(CS11); /* normal mode, clk / 8 */
  TIFR1 = _BV(TOV1) | _BV(OCF1A);
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { set_period(rate_hz); }
  TIMSK1 = _BV(TOIE1) | _BV(OCIE1A);
}

void clock_set_rate(uint16_t rate_hz) {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { set_period(rate_hz); }
}

uint32_t clock_micros(void) {
  uint32_t h;
  uint16_t l;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { read_ticks(&h, &l); }
  return (h << 15) + (l >> 1);
}

ISR(TIMER1_OVF_vect) { ++overflows; }

/* Fires whenever the low 16 bits match; a period longer than one wrap (rates below
 * 31 Hz) sees early matches, which the 32-bit comparison ignores. */
ISR(TIMER1_COMPA_vect) {
  uint32_t h;
  uint16_t l;
  read_ticks(&h, &l);
  uint32_t now = (h << 16) | l;
  if ((int32_t)(now - deadline) < 0) return;
  deadline += period_ticks;
  remainder_acc = (uint16_t)(remainder_acc + period_remainder);
  if (remainder_acc >= rate) {
    remainder_acc = (uint16_t)(remainder_acc - rate);
    ++deadline;
  }
  OCR1A = (uint16_t)deadline;
  clock_sample_time_us = (h << 15) + (l >> 1);
  clock_on_deadline();
}
