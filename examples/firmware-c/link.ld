/* mps2-an386 (Cortex-M4F) under qemu-system-arm: code in SSRAM1 at 0
 * (where the vector table must be), data and stack in SSRAM2 at
 * 0x20000000. qemu's -kernel loads the ELF's sections where they are
 * linked, so .data needs no copy from flash; startup.c still copies it
 * (LMA = VMA here) so the image would run from a real flash too. */
ENTRY(reset_handler)

MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 1M
}

/* The stack: the top 32 KiB of RAM; main.c paints it to measure use. */
_stack_size = 32K;

SECTIONS
{
    .vectors : { KEEP(*(.vectors)) } > CODE
    .text : { *(.text .text.*) *(.rodata .rodata.*) } > CODE
    .ARM.exidx : { *(.ARM.exidx .ARM.exidx.*) } > CODE
    _data_load = LOADADDR(.data);
    .data : { _data_start = .; *(.data .data.*) . = ALIGN(8); _data_end = .; } > RAM AT > CODE
    .bss (NOLOAD) : { _bss_start = .; *(.bss .bss.* COMMON) . = ALIGN(8); _bss_end = .; } > RAM
    _stack_limit = ORIGIN(RAM) + LENGTH(RAM) - _stack_size;
    _stack_top = ORIGIN(RAM) + LENGTH(RAM);
    ASSERT(_bss_end <= _stack_limit, "RAM overflow into the stack")
    /DISCARD/ : { *(.ARM.attributes*) *(.comment) }
}
