/*
 * pil_semihost.h - ARM semihosting calls (bkpt 0xAB), the processor-in-the-loop image's only
 * I/O: QEMU's -semihosting-config enable=on,target=native carries them to the host (files,
 * named pipes, its console, its exit code).
 *
 * Never in a flight image: on silicon without a debugger attached, bkpt 0xAB is a HardFault.
 */
#ifndef PIL_SEMIHOST_H
#define PIL_SEMIHOST_H

#include <stdint.h>

/* SYS_OPEN modes (the ISO C fopen modes of the semihosting specification) */
#define PIL_SH_MODE_RB 1U
#define PIL_SH_MODE_WB 5U

/* The command line (the -semihosting-config arg=... values, space-separated) into buf, NUL
 * terminated; 0 on success. */
int32_t pil_sh_cmdline(char *buf, uint32_t size);

/* open(name, mode): a handle >= 0, or -1. */
int32_t pil_sh_open(const char *name, uint32_t mode);

/* Read exactly len bytes (looping over short reads); 0 when all came, -1 at end of file or
 * on an error. */
int32_t pil_sh_read_all(int32_t fd, void *buf, uint32_t len);

/* Write exactly len bytes; 0 when all went, -1 otherwise. */
int32_t pil_sh_write_all(int32_t fd, const void *buf, uint32_t len);

/* A NUL-terminated message to the host's console (QEMU's stderr/stdout). */
void pil_sh_puts(const char *text);

/* Stop the machine: QEMU exits with 0 when ok, 1 otherwise. */
void pil_sh_exit(int ok) __attribute__((noreturn));

#endif /* PIL_SEMIHOST_H */
