# The board firmware with Debian's toolchain (gcc-avr, avr-libc, arduino-core-avr) and the simavr harness
# (libsimavr-dev). `make -C firmware` (or `make firmware` at the top) builds both into firmware/build/.
# The sketch is compiled as the Arduino IDE would for the Mega 2560 (boards.txt: mega, atmega2560, 16 MHz).

ARDUINO_DIR ?= /usr/share/arduino/hardware/arduino/avr
CORE_DIR := $(ARDUINO_DIR)/cores/arduino
VARIANT_DIR := $(ARDUINO_DIR)/variants/mega
WIRE_DIR := $(ARDUINO_DIR)/libraries/Wire/src
BUILD := build
SKETCH := agribot_board
MCU := atmega2560
F_CPU := 16000000L

AVR_CC := avr-gcc
AVR_CXX := avr-g++
AVR_OBJCOPY := avr-objcopy
AVR_SIZE := avr-size
# Debian's core 1.8.7 meets gcc 5.4, whose <float.h> defines DECIMAL_DIG for C only: C++ needs it named.
DEFS := -mmcu=$(MCU) -DF_CPU=$(F_CPU) -DARDUINO=10807 -DARDUINO_AVR_MEGA2560 -DARDUINO_ARCH_AVR \
        -DDECIMAL_DIG=__DECIMAL_DIG__
INCS := -I$(CORE_DIR) -I$(VARIANT_DIR) -I$(WIRE_DIR) -I$(WIRE_DIR)/utility
CFLAGS := -Os -g -Wall -std=gnu11 -ffunction-sections -fdata-sections $(DEFS) $(INCS)
CXXFLAGS := -Os -g -Wall -std=gnu++11 -fpermissive -fno-exceptions -ffunction-sections -fdata-sections \
            -fno-threadsafe-statics $(DEFS) $(INCS)
ASFLAGS := -x assembler-with-cpp $(DEFS) $(INCS)

CORE_C := $(wildcard $(CORE_DIR)/*.c) $(WIRE_DIR)/utility/twi.c
CORE_CXX := $(wildcard $(CORE_DIR)/*.cpp) $(WIRE_DIR)/Wire.cpp
CORE_S := $(wildcard $(CORE_DIR)/*.S)
CORE_OBJS := $(patsubst %,$(BUILD)/core/%.o,$(notdir $(CORE_C) $(CORE_CXX) $(CORE_S)))
vpath %.c $(CORE_DIR) $(WIRE_DIR)/utility
vpath %.cpp $(CORE_DIR) $(WIRE_DIR)
vpath %.S $(CORE_DIR)

ELF := $(BUILD)/$(SKETCH).elf
HEX := $(BUILD)/$(SKETCH).hex
FIL := $(BUILD)/agribot-fil
SIMAVR_CFLAGS := -O2 -g -Wall -std=gnu11 -I/usr/include/simavr
SIMAVR_LIBS := -lsimavr -lutil -lm

.PHONY: all clean size
all: $(HEX) $(FIL) size

$(BUILD)/core/%.c.o: %.c | $(BUILD)/core
	@echo "  avr-gcc $(notdir $<)" && $(AVR_CC) -c $(CFLAGS) -w $< -o $@
$(BUILD)/core/%.cpp.o: %.cpp | $(BUILD)/core
	@echo "  avr-g++ $(notdir $<)" && $(AVR_CXX) -c $(CXXFLAGS) -w $< -o $@
$(BUILD)/core/%.S.o: %.S | $(BUILD)/core
	@echo "  avr-as $(notdir $<)" && $(AVR_CC) -c $(ASFLAGS) $< -o $@
$(BUILD)/core.a: $(CORE_OBJS)
	@rm -f $@ && avr-ar rcs $@ $^

# The IDE's preprocessing of a sketch is one line here: Arduino.h first (the sketch declares before use).
$(BUILD)/$(SKETCH).cpp: $(SKETCH)/$(SKETCH).ino | $(BUILD)
	{ echo '#include <Arduino.h>'; echo '#line 1 "$(SKETCH).ino"'; cat $<; } > $@
$(BUILD)/$(SKETCH).o: $(BUILD)/$(SKETCH).cpp
	$(AVR_CXX) -c $(CXXFLAGS) -Werror $< -o $@
$(ELF): $(BUILD)/$(SKETCH).o $(BUILD)/core.a
	$(AVR_CC) -mmcu=$(MCU) -Os -Wl,--gc-sections $^ -lm -o $@
$(HEX): $(ELF)
	$(AVR_OBJCOPY) -O ihex -R .eeprom $< $@

size: $(ELF)
	@$(AVR_SIZE) -A $(ELF) | awk -v flash=253952 -v ram=8192 \
	  '$$1==".text"||$$1==".data"{f+=$$2} $$1==".data"||$$1==".bss"||$$1==".noinit"{r+=$$2} \
	   END{printf "firmware: %s flash %d bytes (%.1f%% of %d), RAM %d bytes (%.1f%% of %d) before the stack\n", \
	   "$(ELF)", f, 100*f/flash, flash, r, 100*r/ram, ram}'

$(FIL): fil/agribot_fil.c fil/sensors.c fil/sensors.h | $(BUILD)
	cc $(SIMAVR_CFLAGS) fil/agribot_fil.c fil/sensors.c -o $@ $(SIMAVR_LIBS)

$(BUILD) $(BUILD)/core:
	mkdir -p $@

clean:
	rm -rf $(BUILD)
