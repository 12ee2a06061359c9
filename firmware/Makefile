# Builds the puppet firmware for the Arduino Mega 2560 (ATmega2560, 16 MHz) with
# avr-gcc and avr-libc, and flashes it through the board's stk500v2 bootloader.
#   make                 puppet.elf and puppet.hex in build/
#   make flash PORT=/dev/ttyACM0
# The top-level CMake build compiles the same sources (firmware/CMakeLists.txt).

MCU := atmega2560
F_CPU := 16000000UL
PORT ?= /dev/ttyACM0
BUILD ?= build

CC := avr-gcc
OBJCOPY := avr-objcopy
SIZE := avr-size
CFLAGS := -mmcu=$(MCU) -DF_CPU=$(F_CPU) -std=c99 -Os -g -Wall -Wextra -Werror \
  -ffunction-sections -fdata-sections -I../src
LDFLAGS := -mmcu=$(MCU) -Wl,--gc-sections

SOURCES := main.c clock.c adc.c imu.c uart.c
OBJECTS := $(SOURCES:%.c=$(BUILD)/%.o)

all: $(BUILD)/puppet.hex
	$(SIZE) $(BUILD)/puppet.elf

$(BUILD)/%.o: %.c *.h ../src/device/puppet_protocol.h
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -c $< -o $@

$(BUILD)/puppet.elf: $(OBJECTS)
	$(CC) $(LDFLAGS) $^ -o $@

$(BUILD)/puppet.hex: $(BUILD)/puppet.elf
	$(OBJCOPY) -O ihex -R .eeprom $< $@

# The Mega's bootloader speaks stk500v2 at 115200 baud; opening the port resets it.
flash: $(BUILD)/puppet.hex
	avrdude -p m2560 -c wiring -P $(PORT) -b 115200 -D -U flash:w:$<:i

clean:
	rm -rf $(BUILD)

.PHONY: all flash clean
