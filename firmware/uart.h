/* USART0 (the Mega's USB serial link) with interrupt-driven ring buffers.
 *
 * Transmit: frames are queued whole or not at all, so a full buffer drops a frame
 * (the host sees the sequence gap) instead of blocking the sampling loop or sending
 * half a frame. Receive: the interrupt only stores the byte. */
#ifndef FIRMWARE_UART_H
#define FIRMWARE_UART_H

#include <stdint.h>

void uart_init(void);
/* Queues `length` bytes for sending; returns 0 (and queues nothing) without room. */
uint8_t uart_write(const uint8_t* data, uint8_t length);
/* Takes one received byte; returns 0 when none is waiting. */
uint8_t uart_read(uint8_t* byte);
/* 1 when a received byte is waiting. */
uint8_t uart_has_input(void);
/* 1 when bytes arrived faster than the main loop took them and some were lost. */
uint8_t uart_rx_overflowed(void);

#endif
