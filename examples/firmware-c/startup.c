/* Reset and fault handlers and the vector table of the Cortex-M4F: set up
 * .data and .bss, enable the FPU (the staticlib is built for the hard-float
 * ABI, thumbv7em-none-eabihf), run main, report through semihosting. */
#include <stdint.h>

#include "semihost.h"

extern uint32_t _data_load, _data_start, _data_end, _bss_start, _bss_end, _stack_top;
int main(void);

void reset_handler(void);
void fault_handler(void);

__attribute__((section(".vectors"), used)) static const void *const vectors[16] = {
    &_stack_top,   /* initial SP */
    reset_handler, /* reset */
    fault_handler, /* NMI */
    fault_handler, /* HardFault */
    fault_handler, /* MemManage */
    fault_handler, /* BusFault */
    fault_handler, /* UsageFault */
};

void reset_handler(void) {
    /* CPACR: full access to CP10 and CP11 (the FPU) before any float code. */
    volatile uint32_t *cpacr = (volatile uint32_t *)0xE000ED88u;
    *cpacr |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    for (uint32_t *s = &_data_load, *d = &_data_start; d < &_data_end;) *d++ = *s++;
    for (uint32_t *d = &_bss_start; d < &_bss_end;) *d++ = 0;
    sh_exit(main() != 0);
}

void fault_handler(void) {
    sh_puts("FAULT: an exception reached the fault handler\n");
    sh_exit(1);
}
