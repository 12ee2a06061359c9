/* USART0 ring buffers (see uart.h). */
#include "uart.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "device/puppet_protocol.h"

/* 256 bytes hold five SAMPLE frames (48 bytes each, 4.2 ms on the wire at 115200):
 * more than one period of slack at any rate. Power-of-two sizes make the indices
 * wrap for free. */
#define TX_SIZE 256u
#define RX_SIZE 64u

static volatile uint8_t tx_buffer[TX_SIZE];
static volatile uint8_t tx_head, tx_tail; /* head: next write (main), tail: next send (ISR) */
static volatile uint8_t rx_buffer[RX_SIZE];
static volatile uint8_t rx_head, rx_tail;
static volatile uint8_t rx_overflow;

void uart_init(void) {
  /* U2X with UBRR 16 gives 117647 baud (+2.1%), as the Arduino core does: without U2X
   * the nearest is 111111 (-3.5%), too far for some USB bridges. */
  UCSR0A = _BV(U2X0);
  UBRR0 = (uint16_t)((F_CPU / 8ul + PUPPET_BAUD / 2ul) / PUPPET_BAUD - 1ul);
  UCSR0C = _BV(UCSZ01) | _BV(UCSZ00); /* 8N1 */
  UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

uint8_t uart_write(const uint8_t* data, uint8_t length) {
  uint8_t used = (uint8_t)(tx_head - tx_tail); /* tail only grows under us: safe */
  if ((uint16_t)used + length > TX_SIZE - 1u) return 0;
  uint8_t head = tx_head;
  for (uint8_t i = 0; i < length; ++i) tx_buffer[head++] = data[i];
  tx_head = head;
  UCSR0B |= _BV(UDRIE0);
  return 1;
}

uint8_t uart_read(uint8_t* byte) {
  if (rx_head == rx_tail) return 0;
  *byte = rx_buffer[rx_tail & (RX_SIZE - 1u)];
  ++rx_tail;
  return 1;
}

uint8_t uart_has_input(void) { return rx_head != rx_tail; }

uint8_t uart_rx_overflowed(void) {
  uint8_t o;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    o = rx_overflow;
    rx_overflow = 0;
  }
  return o;
}

ISR(USART0_UDRE_vect) {
  uint8_t tail = tx_tail;
  if (tail == tx_head) {
    UCSR0B &= (uint8_t)~_BV(UDRIE0);
    return;
  }
  UDR0 = tx_buffer[tail];
  tx_tail = (uint8_t)(tail + 1u);
}

ISR(USART0_RX_vect) {
  uint8_t byte = UDR0;
  if ((uint8_t)(rx_head - rx_tail) >= RX_SIZE) {
    rx_overflow = 1;
    return;
  }
  rx_buffer[rx_head & (RX_SIZE - 1u)] = byte;
  ++rx_head;
}
