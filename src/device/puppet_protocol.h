/* The wire protocol between the puppet's firmware and the host, shared verbatim by both
 * (C99, header only, no allocation, builds with avr-gcc and with the host's C++).
 *
 * Link: USB serial, 8N1, PUPPET_BAUD. Both directions carry packets:
 *
 *   packet  = type:u8  sequence:u16  body...  crc:u16
 *   on wire = COBS(packet) 0x00
 *
 * Integers are little-endian. The CRC is CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF,
 * no reflection, no final xor) over type, sequence and body. COBS removes every zero
 * byte from the packet so that 0x00 only ever ends a frame: a receiver that joins
 * mid-stream (or after garbage, or after the bootloader's chatter) drops bytes up to
 * the next 0x00 and is in step again. A frame whose COBS is malformed, whose length
 * does not match its type, or whose CRC fails is dropped whole.
 *
 * The device numbers its packets 0, 1, 2, ... (wrapping at 65536); the host counts a
 * gap as dropped frames. The host numbers its commands the same way and the device
 * echoes the number in its ACK.
 *
 * Device to host:
 *   HELLO   after reset and in answer to IDENTIFY. The host trusts no SAMPLE before it.
 *   SAMPLE  one per sampling period while streaming.
 *   ACK     answers every command: its sequence is the command's, its body the
 *           command's type and a status (PUPPET_ACK_*; 0 = done). A sound packet of
 *           an unknown type is answered with UNKNOWN_COMMAND.
 * Host to device:
 *   START, STOP (streaming), SET_RATE (u16 Hz, 1..PUPPET_MAX_RATE_HZ), IDENTIFY.
 *   The host sends a 0x00 before each command so that it never joins leftover bytes.
 *
 * The quaternion is in the spec's world frame (+Y up): the firmware turns the
 * BNO055's +Z-up output by the fixed Rx(-90 degrees).
 */
#ifndef PUPPET_PROTOCOL_H
#define PUPPET_PROTOCOL_H

#include <stddef.h>
#include <stdint.h>

/* C casts are the only kind C has; C++ includers should not warn about them. */
#if defined(__cplusplus) && defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuseless-cast"
#endif
#endif

#define PUPPET_PROTOCOL_VERSION 1u
#define PUPPET_BAUD 115200ul
#define PUPPET_POT_COUNT 14u
#define PUPPET_DEFAULT_RATE_HZ 60u
#define PUPPET_MAX_RATE_HZ 200u
#define PUPPET_NAME_LENGTH 16u
/* Pot readings are the sum of 16 10-bit conversions: 0..16368. */
#define PUPPET_POT_FULL_SCALE 16368u
/* Quaternion components in units of 1/16384 (the BNO055's own scale). */
#define PUPPET_QUAT_SCALE 16384.0

/* Packet types. */
#define PUPPET_HELLO 0x01u
#define PUPPET_SAMPLE 0x02u
#define PUPPET_ACK 0x03u
#define PUPPET_CMD_START 0x10u
#define PUPPET_CMD_STOP 0x11u
#define PUPPET_CMD_SET_RATE 0x12u
#define PUPPET_CMD_IDENTIFY 0x13u

/* SAMPLE and HELLO flags. */
#define PUPPET_FLAG_IMU_PRESENT 0x01u   /* an orientation sensor answered at start-up */
#define PUPPET_FLAG_IMU_ERROR 0x02u     /* this sample's orientation is stale or invalid */
#define PUPPET_FLAG_ADC_SATURATED 0x04u /* some pot read at 0 or full scale */
#define PUPPET_FLAG_STREAMING 0x08u     /* HELLO only: the device is streaming */

/* ACK status. */
#define PUPPET_ACK_OK 0u
#define PUPPET_ACK_UNKNOWN_COMMAND 1u
#define PUPPET_ACK_BAD_ARGUMENT 2u

/* Body sizes (between sequence and CRC). */
#define PUPPET_HELLO_BODY (1u + 3u + 4u + 1u + 2u + 1u + PUPPET_NAME_LENGTH)
#define PUPPET_SAMPLE_BODY (4u + 1u + 2u * PUPPET_POT_COUNT + 2u * 4u)
#define PUPPET_ACK_BODY 2u
#define PUPPET_HEADER 3u /* type + sequence */
#define PUPPET_CRC 2u
/* The longest body is SAMPLE's (41 bytes; HELLO's is 28). */
#define PUPPET_MAX_BODY PUPPET_SAMPLE_BODY
#define PUPPET_MAX_PACKET (PUPPET_HEADER + PUPPET_MAX_BODY + PUPPET_CRC)
/* COBS adds one byte per 254 and the frame ends in 0x00. */
#define PUPPET_MAX_FRAME (PUPPET_MAX_PACKET + PUPPET_MAX_PACKET / 254u + 2u)

typedef struct {
  uint8_t protocol_version;     /* PUPPET_PROTOCOL_VERSION */
  uint8_t firmware_version[3];  /* major, minor, patch */
  uint32_t device_id;           /* stable per board */
  uint8_t pot_count;            /* PUPPET_POT_COUNT */
  uint16_t rate_hz;             /* current sampling rate */
  uint8_t flags;                /* PUPPET_FLAG_IMU_PRESENT, PUPPET_FLAG_STREAMING */
  char name[PUPPET_NAME_LENGTH]; /* NUL-padded */
} puppet_hello;

typedef struct {
  uint32_t time_us;                /* device clock at the sample, wraps after 71 minutes */
  uint8_t flags;                   /* PUPPET_FLAG_* */
  uint16_t pots[PUPPET_POT_COUNT]; /* raw, 0..PUPPET_POT_FULL_SCALE, in spec column order */
  int16_t quat[4];                 /* w, x, y, z in 1/16384; torso to world */
} puppet_sample;

/* Pot order: the take file's angle columns (../shared/spec/puppet-take.md):
 * l_shoulder_abd, l_shoulder_flex, l_shoulder_twist, l_elbow_flex, r_shoulder_abd,
 * r_shoulder_flex, r_shoulder_twist, r_elbow_flex, l_hip_flex, l_hip_abd, l_knee_flex,
 * r_hip_flex, r_hip_abd, r_knee_flex. */

static inline uint16_t puppet_crc16(const uint8_t* data, size_t length) {
  uint16_t crc = 0xFFFFu;
  for (size_t i = 0; i < length; ++i) {
    crc = (uint16_t)(crc ^ (uint16_t)((uint16_t)data[i] << 8));
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000u) ? (uint16_t)((uint16_t)(crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
    }
  }
  return crc;
}

/* COBS-encodes `length` bytes into `out` (room for length + length / 254 + 1) and
 * returns the encoded length; the caller appends the 0x00 delimiter. */
static inline size_t puppet_cobs_encode(const uint8_t* in, size_t length, uint8_t* out) {
  size_t code_at = 0, written = 1;
  uint8_t code = 1;
  for (size_t i = 0; i < length; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = written++;
      code = 1;
    } else {
      out[written++] = in[i];
      if (++code == 0xFFu) {
        out[code_at] = code;
        code_at = written++;
        code = 1;
      }
    }
  }
  out[code_at] = code;
  return written;
}

/* Decodes one COBS frame (without its 0x00) into `out` (room for `capacity`); returns
 * the decoded length, or 0 when the frame is malformed or does not fit. */
static inline size_t puppet_cobs_decode(const uint8_t* in, size_t length, uint8_t* out,
                                        size_t capacity) {
  size_t read = 0, written = 0;
  while (read < length) {
    uint8_t code = in[read++];
    if (code == 0 || read + (size_t)(code - 1) > length) return 0;
    for (uint8_t i = 1; i < code; ++i) {
      if (written >= capacity || in[read] == 0) return 0;
      out[written++] = in[read++];
    }
    if (code != 0xFFu && read < length) {
      if (written >= capacity) return 0;
      out[written++] = 0;
    }
  }
  return written;
}

static inline void puppet_put_u16(uint8_t* p, uint16_t v) {
  p[0] = (uint8_t)(v & 0xFFu);
  p[1] = (uint8_t)(v >> 8);
}
static inline void puppet_put_u32(uint8_t* p, uint32_t v) {
  puppet_put_u16(p, (uint16_t)(v & 0xFFFFu));
  puppet_put_u16(p + 2, (uint16_t)(v >> 16));
}
static inline uint16_t puppet_get_u16(const uint8_t* p) {
  return (uint16_t)(p[0] | (uint16_t)((uint16_t)p[1] << 8));
}
static inline uint32_t puppet_get_u32(const uint8_t* p) {
  return (uint32_t)puppet_get_u16(p) | ((uint32_t)puppet_get_u16(p + 2) << 16);
}

/* Finishes a packet whose type, sequence and body are in packet[0 .. PUPPET_HEADER +
 * body): appends the CRC, COBS-encodes into `frame` (room for PUPPET_MAX_FRAME) with
 * the trailing 0x00, and returns the frame's length. */
static inline size_t puppet_frame_packet(uint8_t* packet, size_t body, uint8_t* frame) {
  size_t length = PUPPET_HEADER + body;
  puppet_put_u16(packet + length, puppet_crc16(packet, length));
  length += PUPPET_CRC;
  size_t encoded = puppet_cobs_encode(packet, length, frame);
  frame[encoded] = 0;
  return encoded + 1;
}

static inline void puppet_put_header(uint8_t* packet, uint8_t type, uint16_t sequence) {
  packet[0] = type;
  puppet_put_u16(packet + 1, sequence);
}

static inline void puppet_put_hello_body(uint8_t* body, const puppet_hello* h) {
  body[0] = h->protocol_version;
  body[1] = h->firmware_version[0];
  body[2] = h->firmware_version[1];
  body[3] = h->firmware_version[2];
  puppet_put_u32(body + 4, h->device_id);
  body[8] = h->pot_count;
  puppet_put_u16(body + 9, h->rate_hz);
  body[11] = h->flags;
  for (unsigned i = 0; i < PUPPET_NAME_LENGTH; ++i) body[12 + i] = (uint8_t)h->name[i];
}

static inline void puppet_get_hello_body(const uint8_t* body, puppet_hello* h) {
  h->protocol_version = body[0];
  h->firmware_version[0] = body[1];
  h->firmware_version[1] = body[2];
  h->firmware_version[2] = body[3];
  h->device_id = puppet_get_u32(body + 4);
  h->pot_count = body[8];
  h->rate_hz = puppet_get_u16(body + 9);
  h->flags = body[11];
  for (unsigned i = 0; i < PUPPET_NAME_LENGTH; ++i) h->name[i] = (char)body[12 + i];
}

static inline void puppet_put_sample_body(uint8_t* body, const puppet_sample* s) {
  puppet_put_u32(body, s->time_us);
  body[4] = s->flags;
  for (unsigned i = 0; i < PUPPET_POT_COUNT; ++i) puppet_put_u16(body + 5 + 2 * i, s->pots[i]);
  for (unsigned i = 0; i < 4; ++i) {
    puppet_put_u16(body + 5 + 2 * PUPPET_POT_COUNT + 2 * i, (uint16_t)s->quat[i]);
  }
}

static inline void puppet_get_sample_body(const uint8_t* body, puppet_sample* s) {
  s->time_us = puppet_get_u32(body);
  s->flags = body[4];
  for (unsigned i = 0; i < PUPPET_POT_COUNT; ++i) s->pots[i] = puppet_get_u16(body + 5 + 2 * i);
  for (unsigned i = 0; i < 4; ++i) {
    s->quat[i] = (int16_t)puppet_get_u16(body + 5 + 2 * PUPPET_POT_COUNT + 2 * i);
  }
}

/* The body length a packet type must have (commands: SET_RATE 2, others 0), or -1 for
 * an unknown type. */
static inline int puppet_body_length(uint8_t type) {
  switch (type) {
    case PUPPET_HELLO: return (int)PUPPET_HELLO_BODY;
    case PUPPET_SAMPLE: return (int)PUPPET_SAMPLE_BODY;
    case PUPPET_ACK: return (int)PUPPET_ACK_BODY;
    case PUPPET_CMD_START:
    case PUPPET_CMD_STOP:
    case PUPPET_CMD_IDENTIFY: return 0;
    case PUPPET_CMD_SET_RATE: return 2;
    default: return -1;
  }
}

/* Checks a decoded packet (after COBS): known type, matching length, good CRC.
 * Returns 1 when it is sound. */
static inline int puppet_packet_ok(const uint8_t* packet, size_t length) {
  if (length < PUPPET_HEADER + PUPPET_CRC) return 0;
  int body = puppet_body_length(packet[0]);
  if (body < 0 || length != PUPPET_HEADER + (size_t)body + PUPPET_CRC) return 0;
  return puppet_crc16(packet, length - PUPPET_CRC) == puppet_get_u16(packet + length - PUPPET_CRC);
}

#if defined(__cplusplus) && defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#endif /* PUPPET_PROTOCOL_H */
