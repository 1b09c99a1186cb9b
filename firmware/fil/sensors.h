/* Register models of the board's two I2C sensors, as their datasheets give them: the ITG-3200 gyro
 * (InvenSense PS-ITG-3200A-00-01.4) and the ADXL345 accelerometer (Analog Devices ADXL345 Rev. E).
 * Only what the firmware can observe: register reset values, auto-incrementing multi-byte reads and writes, the
 * address straps (AD0 / SDO), and the data registers quantised from the physical input (angular rate, specific
 * force) at the scaling the configuration registers select. Pure C, no simavr. */
#ifndef AGRIBOT_FIL_SENSORS_H
#define AGRIBOT_FIL_SENSORS_H

#include <stdint.h>

#define ITG3200_ADDR_AD0_LOW 0x68
#define ITG3200_ADDR_AD0_HIGH 0x69
#define ADXL345_ADDR_SDO_LOW 0x53
#define ADXL345_ADDR_SDO_HIGH 0x1D

/* The physical input both chips see at one instant: body axes x forward, y left, z up. */
typedef struct sensor_truth_t {
	double rate_dps[3];
	double specific_force_g[3];   /* +1 g on z when level and still */
	double temperature_c;
} sensor_truth_t;

typedef struct i2c_chip_t {
	uint8_t address;              /* 7-bit, as strapped */
	uint8_t regs[64];
	uint8_t pointer;              /* register address of the next read or write */
	void (*sample)(struct i2c_chip_t *chip, const sensor_truth_t *truth);
} i2c_chip_t;

void itg3200_init(i2c_chip_t *chip, uint8_t address);
void adxl345_init(i2c_chip_t *chip, uint8_t address);

/* The chip latches the truth into its data registers (both run their own 100 Hz+ conversion; the firmware's
 * reads are slower than neither). */
void chip_sample(i2c_chip_t *chip, const sensor_truth_t *truth);
/* A write transfer: the first byte sets the register pointer, the following ones are written from it on. */
void chip_write(i2c_chip_t *chip, int first_byte, uint8_t value);
/* A read transfer: the byte at the pointer, the pointer advances. */
uint8_t chip_read(i2c_chip_t *chip);

#endif
