/**
 * @file tork_e2e.h
 * @brief E2E protection of TORK CAN frames, AUTOSAR E2E Profile 1 style (C twin of
 *        protocol/can/e2e.py and of E2ESender / E2EReceiver in protocol/can/counters.py).
 *
 * Frame layout (declared in protocol/can/tork.dbc by E2E_CrcSignal / E2E_CounterSignal /
 * E2E_CrcPolynomial):
 *   byte 0        AUTOSAR CRC8H2F: poly 0x2F, init 0xFF, xor-out 0xFF, not reflected
 *   byte 1 b0..3  alive counter, +1 per frame sent, wraps 15 -> 0 (all 16 values valid)
 *   crc = CRC8H2F(data_id & 0xFF, data_id >> 8, byte 1, ..., byte len-1)
 * The data ID of each frame is in the generated tork_e2e_ids.h (from E2E_DataID).
 *
 * Why CRC8H2F and not E2E Profile 1's SAE J1850 (poly 0x1D): the project requires every 1-,
 * 2- and 3-bit flip of a protected frame to be detected. On these 64-bit frames J1850 has
 * Hamming distance 3 and misses exactly 198 of the 41664 3-bit flips (measured exhaustively);
 * CRC8H2F has Hamming distance 4 here and detects all of them (test_tork_e2e.c checks this).
 * So the scheme is "P01 layout with CRC8H2F", not pure Profile 1.
 *
 * C11, no heap, no globals, no host-only headers: every piece of state is a caller-owned
 * struct (one sender and one receiver per frame type). Ranges of the signals are checked
 * by the cantools-generated tork_<frame>_<signal>_is_in_range(); this file checks length,
 * CRC and counter only. Functions never read past `len` and reject NULL pointers.
 */
#ifndef TORK_E2E_H
#define TORK_E2E_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define TORK_E2E_FRAME_LEN (8u)
#define TORK_E2E_COUNTER_MODULO (16u)

/** Outcome of tork_e2e_check(); names match protocol.can_codec.DecodeStatus. */
typedef enum {
    TORK_E2E_OK = 0,
    TORK_E2E_WRONG_LENGTH = 1,
    TORK_E2E_BAD_CRC = 2,
    TORK_E2E_REPEATED_COUNTER = 3,
    TORK_E2E_COUNTER_JUMP = 4,
    TORK_E2E_BAD_ARGUMENT = 5
} tork_e2e_status_t;

/** Alive counter of one sent frame type. */
typedef struct {
    uint8_t next_counter;
} tork_e2e_sender_t;

/** Counter state of one received frame type. */
typedef struct {
    uint8_t last_counter;
    bool has_last;
} tork_e2e_receiver_t;

/** AUTOSAR CRC8H2F of `len` bytes (poly 0x2F, init 0xFF, xor-out 0xFF).
 *  Check: "123456789" -> 0xDF. */
uint8_t tork_e2e_crc8(const uint8_t *data, size_t len);

/** The E2E CRC of `frame` (byte 0 ignored) under `data_id`; `len` >= 1. */
uint8_t tork_e2e_frame_crc(uint16_t data_id, const uint8_t *frame, size_t len);

/** Alive counter of `frame` (low nibble of byte 1; 0 for NULL). `frame` has >= 2 bytes. */
uint8_t tork_e2e_read_counter(const uint8_t *frame);

void tork_e2e_sender_init(tork_e2e_sender_t *sender);

/** Write the sender's next counter into byte 1 (low nibble), then the CRC into byte 0, and
 *  advance the counter. Returns 0, or -1 (nothing written) for NULL or len != 8. */
int tork_e2e_protect(tork_e2e_sender_t *sender, uint16_t data_id, uint8_t *frame, size_t len);

/** Same as tork_e2e_protect() with an explicit counter (0..15; -1 otherwise). */
int tork_e2e_protect_with_counter(uint16_t data_id, uint8_t counter, uint8_t *frame, size_t len);

void tork_e2e_receiver_init(tork_e2e_receiver_t *receiver);

/** Check length and CRC, then the counter against the last good frame of this type:
 *  first good frame OK; delta (mod 16) 1 -> OK, 0 -> REPEATED_COUNTER (state kept),
 *  else COUNTER_JUMP (state resynchronised). Bad length/CRC leave the state untouched. */
tork_e2e_status_t tork_e2e_check(tork_e2e_receiver_t *receiver, uint16_t data_id,
                                 const uint8_t *frame, size_t len);

/** SIM_Tick's absolute time in ms (protocol version 2: the frame carries TickCounter whole and
 *  SimTime's low 16 bits of ms): the value with low 16 bits `low_ms` nearest to
 *  est = (tick * period_ns + 500000) / 1000000 in [est - 32768, est + 32767], plus 65536 if
 *  that is below 0. `period_ns`: the receiver's tick period (10000000 at 100 Hz). Integer
 *  arithmetic only; the twin of protocol.can.ticktime.tick_time_ms. */
uint64_t tork_tick_time_ms(uint32_t tick, uint16_t low_ms, uint32_t period_ns);

#ifdef __cplusplus
}
#endif

#endif /* TORK_E2E_H */
