/**
 * @file test_tork_e2e.c
 * @brief Host unit test of tork_e2e.[ch] and the generated CAN code on the shared golden
 *        frames (generated/c/can/tork_golden.h, written from protocol/can/golden.py).
 *
 * Build and run (tests/test_protocol_c.py does this):
 *   gcc -std=c11 -Wall -Wextra -Werror -Iprotocol/c -Iprotocol/generated/c/can \
 *       protocol/c/test_tork_e2e.c protocol/c/tork_e2e.c protocol/generated/c/can/tork.c -lm
 * Prints one "group: N passed, M failed" line per group, then the total line
 * "N passed, M failed"; exit status 0 only when nothing failed.
 */
#include <stdio.h>
#include <string.h>

#include "tork.h"
#include "tork_e2e.h"
#include "tork_e2e_ids.h"
#include "tork_golden.h"

typedef struct {
    unsigned passed;
    unsigned failed;
} tally_t;

static void check(tally_t *t, int ok, const char *what, unsigned index)
{
    if (ok) {
        t->passed++;
    } else {
        t->failed++;
        if (t->failed <= 10u) {
            printf("FAIL %s [%u]\n", what, index);
        }
    }
}

static void report(tally_t *total, const tally_t *group, const char *name)
{
    printf("%s: %u passed, %u failed\n", name, group->passed, group->failed);
    total->passed += group->passed;
    total->failed += group->failed;
}

/* Textbook MSB-first CRC-8 with the polynomial the DBC declares (E2E_CrcPolynomial, via the
 * generated tork_e2e_ids.h), init and xor-out 0xFF: ties tork_e2e.c's own constant to the DBC. */
static uint8_t reference_crc8(const uint8_t *data, size_t len)
{
    uint8_t crc = 0xFFu;
    for (size_t i = 0u; i < len; ++i) {
        crc = (uint8_t)(crc ^ data[i]);
        for (unsigned bit = 0u; bit < 8u; ++bit) {
            crc = (crc & 0x80u) != 0u ? (uint8_t)((uint8_t)(crc << 1) ^ TORK_E2E_CRC_POLYNOMIAL)
                                      : (uint8_t)(crc << 1);
        }
    }
    return (uint8_t)(crc ^ 0xFFu);
}

static void test_crc_reference(tally_t *t)
{
    const uint8_t check_string[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    /* CRC8H2F (CRC-8/AUTOSAR) catalogued check value */
    check(t, tork_e2e_crc8(check_string, sizeof check_string) == 0xDFu, "check value", 0u);
    check(t, tork_e2e_crc8(NULL, 0u) == 0x00u, "empty input", 0u);
    check(t, TORK_E2E_CRC_POLYNOMIAL == 0x2Fu, "DBC polynomial is CRC8H2F", 0u);
    /* AUTOSAR SWS CRC Library, Crc_CalculateCRC8H2F examples */
    static const struct {
        uint8_t len;
        uint8_t data[9];
        uint8_t crc;
    } sws[] = {
        {4u, {0x00u, 0x00u, 0x00u, 0x00u}, 0x12u},
        {3u, {0xF2u, 0x01u, 0x83u}, 0xC2u},
        {4u, {0x0Fu, 0xAAu, 0x00u, 0x55u}, 0xC6u},
        {4u, {0x00u, 0xFFu, 0x55u, 0x11u}, 0x77u},
        {9u, {0x33u, 0x22u, 0x55u, 0xAAu, 0xBBu, 0xCCu, 0xDDu, 0xEEu, 0xFFu}, 0x11u},
        {3u, {0x92u, 0x6Bu, 0x55u}, 0x33u},
        {4u, {0xFFu, 0xFFu, 0xFFu, 0xFFu}, 0x6Cu},
    };
    for (unsigned i = 0u; i < sizeof sws / sizeof sws[0]; ++i) {
        check(t, tork_e2e_crc8(sws[i].data, sws[i].len) == sws[i].crc, "AUTOSAR example", i);
    }
    uint8_t buf[16];
    for (unsigned n = 0u; n <= sizeof buf; ++n) {
        for (unsigned k = 0u; k < n; ++k) {
            buf[k] = (uint8_t)(37u * n + 11u * k + 5u);
        }
        check(t, tork_e2e_crc8(buf, n) == reference_crc8(buf, n), "crc8 == DBC polynomial", n);
    }
    /* frame CRC == crc8 over [id lo, id hi, bytes 1..7] */
    const uint8_t frame[8] = {0x00u, 0x13u, 0x37u, 0x00u, 0xFFu, 0x80u, 0x01u, 0x7Eu};
    const uint8_t flat[9] = {0x34u, 0x12u, 0x13u, 0x37u, 0x00u, 0xFFu, 0x80u, 0x01u, 0x7Eu};
    check(t, tork_e2e_frame_crc(0x1234u, frame, 8u) == tork_e2e_crc8(flat, 9u), "id order", 0u);
}

static void test_golden(tally_t *t)
{
    for (size_t i = 0u; i < TORK_GOLDEN_COUNT; ++i) {
        const tork_golden_frame_t *g = tork_golden_frame(i);
        int found = 0;
        uint16_t data_id = tork_e2e_data_id_for(g->frame_id, &found);
        check(t, found == 1, "data id known", (unsigned)i);
        tork_e2e_receiver_t rx;
        tork_e2e_receiver_init(&rx);
        check(t, tork_e2e_check(&rx, data_id, g->data, 8u) == TORK_E2E_OK, "golden E2E ok",
              (unsigned)i);
        uint8_t copy[8];
        memcpy(copy, g->data, 8u);
        copy[0] = 0u;
        check(t, tork_e2e_protect_with_counter(data_id, tork_e2e_read_counter(g->data), copy,
                                               8u) == 0 && memcmp(copy, g->data, 8u) == 0,
              "re-protect reproduces the golden bytes", (unsigned)i);
        uint8_t repacked[8];
        check(t, tork_golden_repack(g->frame_id, g->data, repacked) == 0 &&
                     memcmp(repacked, g->data, 8u) == 0,
              "generated unpack+pack reproduces the golden bytes", (unsigned)i);
    }
    int found = 1;
    (void)tork_e2e_data_id_for(0x7FFu, &found);
    check(t, found == 0, "unknown id", 0u);
}

static void test_counters(tally_t *t)
{
    const uint16_t id = TORK_E2E_DATA_ID_AP_FIN_CMD;
    tork_e2e_sender_t tx;
    tork_e2e_receiver_t rx;
    tork_e2e_sender_init(&tx);
    tork_e2e_receiver_init(&rx);
    uint8_t frame[8] = {0};
    for (unsigned k = 0u; k < 40u; ++k) { /* wraps 15 -> 0 twice */
        frame[2] = (uint8_t)k;
        check(t, tork_e2e_protect(&tx, id, frame, 8u) == 0, "protect", k);
        check(t, tork_e2e_read_counter(frame) == (uint8_t)(k % 16u), "counter value", k);
        check(t, tork_e2e_check(&rx, id, frame, 8u) == TORK_E2E_OK, "in sequence", k);
    }
    check(t, tork_e2e_check(&rx, id, frame, 8u) == TORK_E2E_REPEATED_COUNTER, "repeat", 0u);
    check(t, tork_e2e_check(&rx, id, frame, 8u) == TORK_E2E_REPEATED_COUNTER, "repeat", 1u);
    (void)tork_e2e_protect(&tx, id, frame, 8u); /* counter 8, skipped by the receiver */
    (void)tork_e2e_protect(&tx, id, frame, 8u); /* counter 9 */
    check(t, tork_e2e_check(&rx, id, frame, 8u) == TORK_E2E_COUNTER_JUMP, "jump", 0u);
    (void)tork_e2e_protect(&tx, id, frame, 8u); /* counter 10: back in sequence */
    check(t, tork_e2e_check(&rx, id, frame, 8u) == TORK_E2E_OK, "resynchronised", 0u);
    check(t, tork_e2e_check(&rx, id, frame, 7u) == TORK_E2E_WRONG_LENGTH, "length 7", 0u);
    check(t, tork_e2e_check(&rx, id, frame, 9u) == TORK_E2E_WRONG_LENGTH, "length 9", 0u);
    check(t, tork_e2e_check(NULL, id, frame, 8u) == TORK_E2E_BAD_ARGUMENT, "null rx", 0u);
    check(t, tork_e2e_protect(&tx, id, frame, 7u) == -1, "protect length", 0u);
    check(t, tork_e2e_protect_with_counter(id, 16u, frame, 8u) == -1, "counter 16", 0u);
    uint8_t other[8];
    memcpy(other, frame, 8u);
    (void)tork_e2e_protect_with_counter(TORK_E2E_DATA_ID_AP_THRUSTER_CMD, 11u, other, 8u);
    check(t, tork_e2e_check(&rx, id, other, 8u) == TORK_E2E_BAD_CRC, "wrong data id", 0u);
}

static int flipped_detected(const uint8_t *data, uint16_t data_id, unsigned n,
                            const unsigned *bits)
{
    uint8_t f[8];
    memcpy(f, data, 8u);
    for (unsigned k = 0u; k < n; ++k) {
        f[bits[k] / 8u] ^= (uint8_t)(1u << (bits[k] % 8u));
    }
    tork_e2e_receiver_t rx;
    tork_e2e_receiver_init(&rx);
    return tork_e2e_check(&rx, data_id, f, 8u) == TORK_E2E_BAD_CRC;
}

/* The requirement: every 1-, 2- and 3-bit flip of every protected frame is detected, i.e.
 * tork_e2e_check() returns TORK_E2E_BAD_CRC for each of the 64 + 2016 + 41664 flipped frames
 * of every golden frame (one per frame type). CRC8H2F has Hamming distance 4 at this length;
 * SAE J1850 (0x1D), E2E Profile 1's CRC, would miss 198 of the 3-bit flips
 * (tests/test_protocol_e2e.py keeps that measurement). */

static void test_bit_flips(tally_t *t)
{
    /* the golden table holds every frame type exactly once */
    check(t, TORK_GOLDEN_COUNT == TORK_E2E_FRAME_COUNT, "one golden frame per frame type", 0u);
    for (size_t i = 0u; i < TORK_GOLDEN_COUNT; ++i) {
        for (size_t j = 0u; j < i; ++j) {
            check(t, tork_golden_frame(i)->frame_id != tork_golden_frame(j)->frame_id,
                  "golden frame ids distinct", (unsigned)i);
        }
    }
    unsigned total_flips = 0u;
    unsigned total_undetected[4] = {0u, 0u, 0u, 0u};
    for (size_t i = 0u; i < TORK_GOLDEN_COUNT; ++i) {
        const tork_golden_frame_t *g = tork_golden_frame(i);
        int found = 0;
        uint16_t data_id = tork_e2e_data_id_for(g->frame_id, &found);
        check(t, found == 1, "data id known", (unsigned)i);
        unsigned undetected[4] = {0u, 0u, 0u, 0u};
        unsigned flips[4] = {0u, 0u, 0u, 0u};
        unsigned bits[3];
        for (bits[0] = 0u; bits[0] < 64u; ++bits[0]) {
            flips[1]++;
            undetected[1] += flipped_detected(g->data, data_id, 1u, bits) ? 0u : 1u;
            for (bits[1] = bits[0] + 1u; bits[1] < 64u; ++bits[1]) {
                flips[2]++;
                undetected[2] += flipped_detected(g->data, data_id, 2u, bits) ? 0u : 1u;
                for (bits[2] = bits[1] + 1u; bits[2] < 64u; ++bits[2]) {
                    flips[3]++;
                    undetected[3] += flipped_detected(g->data, data_id, 3u, bits) ? 0u : 1u;
                }
            }
        }
        check(t, flips[1] == 64u && flips[2] == 2016u && flips[3] == 41664u, "flip counts",
              (unsigned)i);
        check(t, undetected[1] == 0u, "every 1-bit flip detected", (unsigned)i);
        check(t, undetected[2] == 0u, "every 2-bit flip detected", (unsigned)i);
        check(t, undetected[3] == 0u, "every 3-bit flip detected", (unsigned)i);
        total_flips += flips[1] + flips[2] + flips[3];
        for (unsigned w = 1u; w <= 3u; ++w) {
            total_undetected[w] += undetected[w];
        }
    }
    printf("bit_flips detail: %u frame types, %u flipped frames, undetected 1-bit %u, "
           "2-bit %u, 3-bit %u\n", (unsigned)TORK_GOLDEN_COUNT, total_flips,
           total_undetected[1], total_undetected[2], total_undetected[3]);
}

int main(void)
{
    tally_t total = {0u, 0u};
    tally_t g;
    g = (tally_t){0u, 0u}; test_crc_reference(&g); report(&total, &g, "crc_reference");
    g = (tally_t){0u, 0u}; test_golden(&g); report(&total, &g, "golden_frames");
    g = (tally_t){0u, 0u}; test_counters(&g); report(&total, &g, "counters");
    g = (tally_t){0u, 0u}; test_bit_flips(&g); report(&total, &g, "bit_flips");
    printf("%u passed, %u failed\n", total.passed, total.failed);
    return total.failed == 0u ? 0 : 1;
}
