/* pil_semihost.c - ARM semihosting calls (see pil_semihost.h). */
#include "pil_semihost.h"

#include <stddef.h>

#define SYS_OPEN 0x01U
#define SYS_WRITE0 0x04U
#define SYS_WRITE 0x05U
#define SYS_READ 0x06U
#define SYS_GET_CMDLINE 0x15U
#define SYS_EXIT 0x18U
#define ADP_STOPPED_APPLICATION_EXIT 0x20026U
#define ADP_STOPPED_RUN_TIME_ERROR 0x20023U

/* r0 = operation, r1 = its argument (a parameter block or a value); the result in r0 */
static int32_t call(uint32_t op, uintptr_t arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register uintptr_t r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return (int32_t)r0;
}

static uint32_t length(const char *text)
{
    uint32_t n = 0U;
    while (text[n] != '\0') {
        ++n;
    }
    return n;
}

int32_t pil_sh_cmdline(char *buf, uint32_t size)
{
    uintptr_t block[2] = {(uintptr_t)buf, (uintptr_t)size};
    const int32_t r = call(SYS_GET_CMDLINE, (uintptr_t)block);
    if ((r == 0) && (block[1] < size)) {
        buf[block[1]] = '\0';
    } else if (size > 0U) {
        buf[0] = '\0';
    } else {
        /* nothing to terminate */
    }
    return (r == 0) ? 0 : -1;
}

int32_t pil_sh_open(const char *name, uint32_t mode)
{
    const uintptr_t block[3] = {(uintptr_t)name, (uintptr_t)mode, (uintptr_t)length(name)};
    return call(SYS_OPEN, (uintptr_t)block);
}

/* SYS_READ or SYS_WRITE of len bytes at addr until all are moved: 0, or -1 when a call
 * fails or moves nothing (for SYS_READ: end of file). The result of each call is the bytes
 * NOT moved. */
static int32_t transfer_all(uint32_t op, int32_t fd, uintptr_t addr, uint32_t len)
{
    uintptr_t p = addr;
    uint32_t left = len;
    int32_t status = 0;
    while ((left > 0U) && (status == 0)) {
        const uintptr_t block[3] = {(uintptr_t)fd, p, (uintptr_t)left};
        const int32_t r = call(op, (uintptr_t)block);
        if ((r < 0) || ((uint32_t)r >= left)) {
            status = -1;
        } else {
            p += (uintptr_t)(left - (uint32_t)r);
            left = (uint32_t)r;
        }
    }
    return status;
}

int32_t pil_sh_read_all(int32_t fd, void *buf, uint32_t len)
{
    return transfer_all(SYS_READ, fd, (uintptr_t)buf, len);
}

int32_t pil_sh_write_all(int32_t fd, const void *buf, uint32_t len)
{
    return transfer_all(SYS_WRITE, fd, (uintptr_t)buf, len);
}

void pil_sh_puts(const char *text)
{
    (void)call(SYS_WRITE0, (uintptr_t)text);
}

void pil_sh_exit(int ok)
{
    (void)call(SYS_EXIT, ok ? ADP_STOPPED_APPLICATION_EXIT : ADP_STOPPED_RUN_TIME_ERROR);
    for (;;) {
    }
}
