/* fuzz_mavlink.c - libFuzzer harness: the generated MAVLink 2 parser (mavlink_parse_char, the
 * tork dialect) on an arbitrary byte stream. Property: every message it accepts is of an id
 * it knows, and serialises back (finalised as a sender would) to bytes that parse again to
 * the same id, sequence,
 * sender and payload (zero-extended: serialising trims trailing zeros). */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "tork_mavlink.h"

static int reparse(const mavlink_message_t *m)
{
    /* serialise it again as a sender would: finalised (trimmed, CRC of what is sent) with
     * its own sequence number and ids */
    const mavlink_msg_entry_t *e = mavlink_get_msg_entry(m->msgid);
    if (e == NULL) {
        return 0; /* the parser accepted an id it cannot check */
    }
    mavlink_message_t copy = *m;
    mavlink_get_channel_status(MAVLINK_COMM_2)->current_tx_seq = m->seq;
    mavlink_get_channel_status(MAVLINK_COMM_2)->flags = 0;
    mavlink_finalize_message_chan(&copy, m->sysid, m->compid, MAVLINK_COMM_2, e->min_msg_len,
                                  m->len, e->crc_extra);
    uint8_t buf[MAVLINK_MAX_PACKET_LEN];
    const uint16_t n = mavlink_msg_to_send_buffer(buf, &copy);
    mavlink_message_t again;
    mavlink_status_t st;
    memset(&st, 0, sizeof st);
    memset(&again, 0, sizeof again);
    int got = 0;
    mavlink_reset_channel_status(MAVLINK_COMM_1);
    for (uint16_t i = 0U; i < n; ++i) {
        if (mavlink_parse_char(MAVLINK_COMM_1, buf[i], &again, &st) == MAVLINK_FRAMING_OK) {
            got = 1;
        }
    }
    if (!got || again.msgid != m->msgid || again.seq != m->seq || again.sysid != m->sysid ||
        again.compid != m->compid) {
        return 0;
    }
    /* MAVLink 2 trims trailing zero bytes of the payload when it serialises: compare the
     * payloads zero-extended to the longer of the two */
    const uint8_t *a = (const uint8_t *)_MAV_PAYLOAD(&again);
    const uint8_t *b = (const uint8_t *)_MAV_PAYLOAD(m);
    const unsigned longer = (again.len > m->len) ? again.len : m->len;
    for (unsigned i = 0U; i < longer; ++i) {
        const uint8_t x = (i < again.len) ? a[i] : 0U;
        const uint8_t y = (i < m->len) ? b[i] : 0U;
        if (x != y) {
            return 0;
        }
    }
    return 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mavlink_message_t msg;
    mavlink_status_t status;
    memset(&msg, 0, sizeof msg);
    memset(&status, 0, sizeof status);
    mavlink_reset_channel_status(MAVLINK_COMM_0);
    for (size_t i = 0U; i < size; ++i) {
        if (mavlink_parse_char(MAVLINK_COMM_0, data[i], &msg, &status) == MAVLINK_FRAMING_OK) {
            if (msg.len > MAVLINK_MAX_PAYLOAD_LEN || !reparse(&msg)) {
                abort();
            }
        }
    }
    return 0;
}
