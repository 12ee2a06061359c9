# Builds the AVR firmware (puppet.elf, puppet.hex) from the top-level build when
# avr-gcc is installed. The project's toolchain is the host's C++ one, so the
# firmware is a custom command, not a second toolchain; firmware/Makefile builds the
# same files for flashing without CMake.
find_program(PUPPETSEARCH_AVR_GCC avr-gcc)
find_program(PUPPETSEARCH_AVR_OBJCOPY avr-objcopy)
if(NOT PUPPETSEARCH_AVR_GCC OR NOT PUPPETSEARCH_AVR_OBJCOPY)
  message(STATUS "avr-gcc not found: the puppet firmware and its simulator tests are skipped")
  return()
endif()

set(sources main.c clock.c adc.c imu.c uart.c)
list(TRANSFORM sources PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/")
file(GLOB headers CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.h")
set(elf "${CMAKE_CURRENT_BINARY_DIR}/puppet.elf")
set(hex "${CMAKE_CURRENT_BINARY_DIR}/puppet.hex")

add_custom_command(
  OUTPUT "${elf}" "${hex}"
  COMMAND "${PUPPETSEARCH_AVR_GCC}" -mmcu=atmega2560 -DF_CPU=16000000UL -std=c99 -Os -g
          -Wall -Wextra -Werror -ffunction-sections -fdata-sections -Wl,--gc-sections
          "-I${PROJECT_SOURCE_DIR}/src" ${sources} -o "${elf}"
  COMMAND "${PUPPETSEARCH_AVR_OBJCOPY}" -O ihex -R .eeprom "${elf}" "${hex}"
  DEPENDS ${sources} ${headers} "${PROJECT_SOURCE_DIR}/src/device/puppet_protocol.h"
  COMMENT "Building the puppet firmware for the ATmega2560"
  VERBATIM)
add_custom_target(puppet_firmware ALL DEPENDS "${elf}" "${hex}")
set_target_properties(puppet_firmware PROPERTIES ELF_FILE "${elf}")
