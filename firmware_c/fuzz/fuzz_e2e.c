/* fuzz_e2e.c - libFuzzer harness: the E2E receive check (protocol/c/tork_e2e.c) on arbitrary
 * frames. Input: 2 bytes data id (little endian), then up to 8 frames of any length, each
 * prefixed by its length byte, checked in order by one receiver. Property: a frame is accepted
 * (OK, REPEATED_COUNTER, COUNTER_JUMP) only if it is 8 bytes long and its CRC byte is the
 * frame CRC of its data id; the status is always one of the enum's. */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "tork_e2e.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 2U) {
        return 0;
    }
    const uint16_t data_id = (uint16_t)(data[0] | (data[1] << 8));
    tork_e2e_receiver_t rx;
    tork_e2e_receiver_init(&rx);
    size_t i = 2U;
    for (int n = 0; (n < 8) && (i < size); ++n) {
        size_t len = data[i++];
        if (len > size - i) {
            len = size - i;
        }
        const uint8_t *frame = data + i;
        const tork_e2e_status_t st = tork_e2e_check(&rx, data_id, frame, len);
        if ((int)st < (int)TORK_E2E_OK || (int)st > (int)TORK_E2E_BAD_ARGUMENT) {
            abort();
        }
        if ((st == TORK_E2E_OK) || (st == TORK_E2E_REPEATED_COUNTER) ||
            (st == TORK_E2E_COUNTER_JUMP)) {
            if ((len != TORK_E2E_FRAME_LEN) || (tork_e2e_frame_crc(data_id, frame, len) != frame[0])) {
                abort(); /* accepted without an intact frame */
            }
        }
        i += len;
    }
    return 0;
}
