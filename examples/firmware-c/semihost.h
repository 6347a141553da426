/* ARM semihosting (qemu: -semihosting-config enable=on,target=native):
 * SYS_WRITE0 prints a NUL-terminated string on the host's stdout,
 * SYS_EXIT ends the emulation with a status. */
#ifndef SEMIHOST_H
#define SEMIHOST_H
#include <stdint.h>

void sh_puts(const char *s);
void sh_put_u32(uint32_t v);      /* decimal */
void sh_put_hex32(uint32_t v);    /* 0x%08x */
_Noreturn void sh_exit(int failed);
#endif
