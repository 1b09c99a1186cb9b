#include "sensors.h"

#include <math.h>
#include <string.h>

/* ITG-3200 register map (datasheet section 8) */
enum {
	ITG_WHO_AM_I = 0x00, ITG_SMPLRT_DIV = 0x15, ITG_DLPF_FS = 0x16, ITG_INT_CFG = 0x17, ITG_INT_STATUS = 0x1A,
	ITG_TEMP_OUT_H = 0x1B, ITG_GYRO_XOUT_H = 0x1D, ITG_PWR_MGM = 0x3E,
};
#define ITG_ID_RESET 0x68            /* bits 6..1 = 110100, whatever AD0 is */
#define ITG_FS_SEL_MASK 0x18
#define ITG_FS_SEL_2000DPS 0x18      /* the only setting the datasheet allows */
#define ITG_LSB_PER_DPS 14.375
#define ITG_TEMP_OFFSET_LSB -13200.0 /* at 35 degC */
#define ITG_TEMP_OFFSET_C 35.0
#define ITG_TEMP_LSB_PER_C 280.0
#define ITG_SLEEP 0x40

/* ADXL345 register map (datasheet table 19) */
enum {
	ADXL_DEVID = 0x00, ADXL_BW_RATE = 0x2C, ADXL_POWER_CTL = 0x2D, ADXL_DATA_FORMAT = 0x31, ADXL_DATAX0 = 0x32,
};
#define ADXL_DEVID_RESET 0xE5
#define ADXL_BW_RATE_RESET 0x0A
#define ADXL_MEASURE 0x08
#define ADXL_FULL_RES 0x08
#define ADXL_RANGE_MASK 0x03
#define ADXL_G_PER_LSB 0.0039        /* full resolution at any range; 10-bit mode at +-2 g */

static int16_t clip16(double v, double lo, double hi)
{
	double r = round(v);
	return (int16_t)(r < lo ? lo : r > hi ? hi : r);
}

static void itg3200_sample(i2c_chip_t *c, const sensor_truth_t *t)
{
	if (c->regs[ITG_PWR_MGM] & ITG_SLEEP)
		return;                      /* asleep: the data registers keep their last values */
	int16_t temp = clip16(ITG_TEMP_OFFSET_LSB + (t->temperature_c - ITG_TEMP_OFFSET_C) * ITG_TEMP_LSB_PER_C,
	                      -32768, 32767);
	c->regs[ITG_TEMP_OUT_H] = (uint8_t)(temp >> 8);
	c->regs[ITG_TEMP_OUT_H + 1] = (uint8_t)temp;
	/* FS_SEL other than 3 is "reserved": this model gives no rate data there, so a firmware that forgets to
	 * configure the range reads zeros (a test catches it) instead of a plausible scaling. */
	int configured = (c->regs[ITG_DLPF_FS] & ITG_FS_SEL_MASK) == ITG_FS_SEL_2000DPS;
	for (int i = 0; i < 3; i++) {
		int16_t v = configured ? clip16(t->rate_dps[i] * ITG_LSB_PER_DPS, -32768, 32767) : 0;
		c->regs[ITG_GYRO_XOUT_H + 2 * i] = (uint8_t)(v >> 8);      /* big-endian */
		c->regs[ITG_GYRO_XOUT_H + 2 * i + 1] = (uint8_t)v;
	}
}

static void adxl345_sample(i2c_chip_t *c, const sensor_truth_t *t)
{
	if (!(c->regs[ADXL_POWER_CTL] & ADXL_MEASURE))
		return;                      /* standby: no conversions */
	uint8_t fmt = c->regs[ADXL_DATA_FORMAT];
	int range = fmt & ADXL_RANGE_MASK;            /* +-2, 4, 8, 16 g */
	double g_per_lsb = (fmt & ADXL_FULL_RES) ? ADXL_G_PER_LSB : ADXL_G_PER_LSB * (1 << range);
	double max_counts = (fmt & ADXL_FULL_RES) ? (double)(512 << range) : 512.0;   /* 10..13 bits signed */
	for (int i = 0; i < 3; i++) {
		int16_t v = clip16(t->specific_force_g[i] / g_per_lsb, -max_counts, max_counts - 1);
		c->regs[ADXL_DATAX0 + 2 * i] = (uint8_t)v;                 /* little-endian, right-justified */
		c->regs[ADXL_DATAX0 + 2 * i + 1] = (uint8_t)(v >> 8);
	}
}

void itg3200_init(i2c_chip_t *c, uint8_t address)
{
	memset(c, 0, sizeof(*c));
	c->address = address;
	c->regs[ITG_WHO_AM_I] = ITG_ID_RESET;
	c->sample = itg3200_sample;
}

void adxl345_init(i2c_chip_t *c, uint8_t address)
{
	memset(c, 0, sizeof(*c));
	c->address = address;
	c->regs[ADXL_DEVID] = ADXL_DEVID_RESET;
	c->regs[ADXL_BW_RATE] = ADXL_BW_RATE_RESET;
	c->sample = adxl345_sample;
}

void chip_sample(i2c_chip_t *c, const sensor_truth_t *t)
{
	c->sample(c, t);
}

static int read_only(const i2c_chip_t *c, uint8_t reg)
{
	if (c->sample == itg3200_sample)
		return reg == ITG_WHO_AM_I ? 0 : (reg >= ITG_INT_STATUS && reg < ITG_PWR_MGM);
	return reg == ADXL_DEVID || reg >= ADXL_DATAX0;
}

void chip_write(i2c_chip_t *c, int first_byte, uint8_t value)
{
	if (first_byte) {
		c->pointer = value & 0x3F;
		return;
	}
	if (!read_only(c, c->pointer))
		c->regs[c->pointer] = value;
	c->pointer = (c->pointer + 1) & 0x3F;
}

uint8_t chip_read(i2c_chip_t *c)
{
	uint8_t v = c->regs[c->pointer];
	c->pointer = (c->pointer + 1) & 0x3F;
	return v;
}
