/* fuzz_can_unpack.c - libFuzzer harness: every generated CAN unpacker (protocol/generated/c/
 * can/tork.c, cantools) on arbitrary bytes of any length. Input byte 0 selects the frame,
 * the rest is its payload. Property: where unpack succeeds, pack(unpack(x)) is a fixed point
 * of unpack-then-pack (no field is read in a way pack does not write back). */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "tork.h"

#define ROUND_TRIP(name)                                                                  \
    do {                                                                                  \
        struct tork_##name##_t m1;                                                        \
        struct tork_##name##_t m2;                                                        \
        uint8_t b1[8];                                                                    \
        uint8_t b2[8];                                                                    \
        if (tork_##name##_unpack(&m1, payload, len) == 0) {                              \
            const int n1 = tork_##name##_pack(b1, &m1, sizeof b1);                        \
            if (n1 < 0) {                                                                 \
                abort();                                                                  \
            }                                                                             \
            if (tork_##name##_unpack(&m2, b1, (size_t)n1) != 0) {                        \
                abort();                                                                  \
            }                                                                             \
            const int n2 = tork_##name##_pack(b2, &m2, sizeof b2);                        \
            if ((n2 != n1) || (memcmp(b1, b2, (size_t)n1) != 0)) {                        \
                abort();                                                                  \
            }                                                                             \
        }                                                                                 \
    } while (0)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1U) {
        return 0;
    }
    const uint8_t *payload = data + 1;
    const size_t len = size - 1U;
    switch (data[0] % 15U) {
    case 0: ROUND_TRIP(sim_tick); break;
    case 1: ROUND_TRIP(ap_fin_cmd); break;
    case 2: ROUND_TRIP(ap_thruster_cmd); break;
    case 3: ROUND_TRIP(nav_attitude); break;
    case 4: ROUND_TRIP(nav_rates); break;
    case 5: ROUND_TRIP(nav_velocity); break;
    case 6: ROUND_TRIP(nav_depth); break;
    case 7: ROUND_TRIP(nav_position); break;
    case 8: ROUND_TRIP(fin_feedback); break;
    case 9: ROUND_TRIP(thr_feedback); break;
    case 10: ROUND_TRIP(ap_status); break;
    case 11: ROUND_TRIP(fin_status); break;
    case 12: ROUND_TRIP(thr_status); break;
    case 13: ROUND_TRIP(nav_status); break;
    default: ROUND_TRIP(sim_status); break;
    }
    return 0;
}
