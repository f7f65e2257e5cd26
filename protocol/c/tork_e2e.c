/**
 * @file tork_e2e.c
 * @brief E2E CRC8H2F (CRC-8, poly 0x2F) and alive counter of TORK CAN frames (see tork_e2e.h).
 *
 * The CRC is computed bit by bit (no lookup table, so no file-scope data at all); a frame is
 * 9 bytes of CRC input, 72 shift steps.
 */
#include "tork_e2e.h"

#define TORK_E2E_POLY ((uint8_t)0x2Fu) /* CRC8H2F, not J1850's 0x1D: see tork_e2e.h */
#define TORK_E2E_INIT ((uint8_t)0xFFu)
#define TORK_E2E_XOR_OUT ((uint8_t)0xFFu)

static uint8_t crc8_step(uint8_t crc, uint8_t byte)
{
    crc = (uint8_t)(crc ^ byte);
    for (unsigned bit = 0u; bit < 8u; ++bit) {
        if ((crc & 0x80u) != 0u) {
            crc = (uint8_t)((uint8_t)(crc << 1) ^ TORK_E2E_POLY);
        } else {
            crc = (uint8_t)(crc << 1);
        }
    }
    return crc;
}

uint8_t tork_e2e_crc8(const uint8_t *data, size_t len)
{
    uint8_t crc = TORK_E2E_INIT;
    if (data == NULL) {
        len = 0u;
    }
    for (size_t i = 0u; i < len; ++i) {
        crc = crc8_step(crc, data[i]);
    }
    return (uint8_t)(crc ^ TORK_E2E_XOR_OUT);
}

uint8_t tork_e2e_frame_crc(uint16_t data_id, const uint8_t *frame, size_t len)
{
    uint8_t crc = TORK_E2E_INIT;
    crc = crc8_step(crc, (uint8_t)(data_id & 0xFFu));
    crc = crc8_step(crc, (uint8_t)(data_id >> 8));
    if (frame != NULL) {
        for (size_t i = 1u; i < len; ++i) {
            crc = crc8_step(crc, frame[i]);
        }
    }
    return (uint8_t)(crc ^ TORK_E2E_XOR_OUT);
}

uint8_t tork_e2e_read_counter(const uint8_t *frame)
{
    if (frame == NULL) {
        return 0u;
    }
    return (uint8_t)(frame[1] & 0x0Fu);
}

void tork_e2e_sender_init(tork_e2e_sender_t *sender)
{
    if (sender != NULL) {
        sender->next_counter = 0u;
    }
}

int tork_e2e_protect_with_counter(uint16_t data_id, uint8_t counter, uint8_t *frame, size_t len)
{
    if (frame == NULL || len != TORK_E2E_FRAME_LEN || counter >= TORK_E2E_COUNTER_MODULO) {
        return -1;
    }
    frame[1] = (uint8_t)((frame[1] & 0xF0u) | counter);
    frame[0] = tork_e2e_frame_crc(data_id, frame, len);
    return 0;
}

int tork_e2e_protect(tork_e2e_sender_t *sender, uint16_t data_id, uint8_t *frame, size_t len)
{
    if (sender == NULL) {
        return -1;
    }
    uint8_t counter = (uint8_t)(sender->next_counter % TORK_E2E_COUNTER_MODULO);
    if (tork_e2e_protect_with_counter(data_id, counter, frame, len) != 0) {
        return -1;
    }
    sender->next_counter = (uint8_t)((counter + 1u) % TORK_E2E_COUNTER_MODULO);
    return 0;
}

void tork_e2e_receiver_init(tork_e2e_receiver_t *receiver)
{
    if (receiver != NULL) {
        receiver->last_counter = 0u;
        receiver->has_last = false;
    }
}

tork_e2e_status_t tork_e2e_check(tork_e2e_receiver_t *receiver, uint16_t data_id,
                                 const uint8_t *frame, size_t len)
{
    if (receiver == NULL || frame == NULL) {
        return TORK_E2E_BAD_ARGUMENT;
    }
    if (len != TORK_E2E_FRAME_LEN) {
        return TORK_E2E_WRONG_LENGTH;
    }
    if (frame[0] != tork_e2e_frame_crc(data_id, frame, len)) {
        return TORK_E2E_BAD_CRC;
    }
    uint8_t counter = tork_e2e_read_counter(frame);
    tork_e2e_status_t status = TORK_E2E_OK;
    if (receiver->has_last) {
        uint8_t delta = (uint8_t)((counter - receiver->last_counter) & 0x0Fu);
        if (delta == 0u) {
            return TORK_E2E_REPEATED_COUNTER;
        }
        if (delta != 1u) {
            status = TORK_E2E_COUNTER_JUMP;
        }
    }
    receiver->last_counter = counter;
    receiver->has_last = true;
    return status;
}

uint64_t tork_tick_time_ms(uint32_t tick, uint16_t low_ms, uint32_t period_ns)
{
    const uint64_t est = (((uint64_t)tick * (uint64_t)period_ns) + 500000u) / 1000000u;
    const uint32_t d = ((uint32_t)low_ms - (uint32_t)(est & 0xFFFFu)) & 0xFFFFu;
    uint64_t t = est + (uint64_t)d;
    if (d >= 0x8000u) {
        const uint64_t back = (uint64_t)(0x10000u - d);
        t = (est >= back) ? (est - back) : t; /* below 0: the candidate 2^16 higher */
    }
    return t;
}
