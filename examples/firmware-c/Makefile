# C firmware for qemu mps2-an386 (Cortex-M4F) against the thumbv7em
# staticlib of crates/sbw-ffi. scripts/firmware_c.sh builds the library
# (cargo --profile ffi) and runs this; by hand:
#   make LIB=../../target/thumbv7em-none-eabihf/ffi/libsbw_ffi.a
CC = arm-none-eabi-gcc
ROOT ?= ../..
LIB ?= $(ROOT)/target/thumbv7em-none-eabihf/ffi/libsbw_ffi.a
OUT ?= $(ROOT)/target/firmware-c
CFLAGS = -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2 -std=c11 \
	-ffp-contract=off -ffunction-sections -fdata-sections -Wall -Wextra -Werror \
	-I$(ROOT)/crates/sbw-ffi/include
LDFLAGS = -nostdlib -nostartfiles -T link.ld -Wl,--gc-sections -Wl,-z,noexecstack -Wl,-Map=$(OUT)/firmware.map

$(OUT)/firmware.elf: main.c startup.c semihost.c semihost.h link.ld $(LIB) | $(OUT)
	$(CC) $(CFLAGS) $(LDFLAGS) main.c startup.c semihost.c $(LIB) -lgcc -o $@

$(OUT):
	mkdir -p $@

.PHONY: clean
clean:
	rm -f $(OUT)/firmware.elf $(OUT)/firmware.map
