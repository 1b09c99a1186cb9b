/* agribot-fil: the board firmware in the loop. The built image runs on simavr's ATmega2560 with the ITG-3200
 * and ADXL345 modelled on its TWI, UART0 (the host link) bridged to a pseudo-terminal that the real Python
 * driver opens, UART1 fed GPS bytes, the wheel PWM/direction and valve pins read back, and wheel-encoder edges
 * fed to port K. Simulated time advances only when the controller (Python, on stdin/stdout) says so:
 *
 *   stdout at start:  PTY <path>
 *   S <dt_us> <host_bytes> <gx> <gy> <gz> <ax> <ay> <az> <temp_c> <left_ticks> <right_ticks> <bus_held>
 *       run dt_us of AVR time with this truth (deg/s, g, degC, cumulative encoder ticks); host_bytes is the
 *       total the host has written to the pty so far (waited for, so each step sees exactly the bytes written
 *       before it: the run is deterministic); bus_held 1 holds the I2C bus (SDA) low.
 *   -> R <t_us> <left_duty> <left_dir> <right_duty> <right_dir> <valve_mask> <resets> <board_bytes>
 *       duty 0..255 as the H-bridge sees it, dir 0/1, board_bytes the total written to the pty so far.
 *   G <hex bytes>   queue bytes on the GPS UART (UART1), paced by its baud rate
 *   Q               quit
 * Usage: agribot-fil <firmware.elf> [gyro_address] [accel_address]   (addresses in hex, e.g. 0x69)
 */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>

#include "avr_ioport.h"
#include "avr_twi.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_cycle_timers.h"
#include "sim_elf.h"
#include "sensors.h"

#define MCU "atmega2560"
#define F_CPU_HZ 16000000UL
#define CYCLES_PER_US (F_CPU_HZ / 1000000UL)
#define HOST_WAIT_MS 2000            /* the host's bytes are in the pty within this, or the controller erred */
#define QUEUE_BYTES 65536

/* ATmega2560 data-space addresses (datasheet "Register Summary") of what the harness reads back. */
#define A_PORTA 0x22
#define A_DDRA 0x21
#define A_PORTB 0x25
#define A_DDRB 0x24
#define A_PORTC 0x28
#define A_DDRC 0x27
#define A_PORTD 0x2B
#define A_DDRD 0x2A
#define A_PORTE 0x2E
#define A_DDRE 0x2D
#define A_PORTG 0x34
#define A_DDRG 0x33
#define A_PORTH 0x102
#define A_DDRH 0x101
#define A_PINK 0x106
#define A_PORTL 0x10B
#define A_DDRL 0x10A
#define A_TCCR3A 0x90
#define A_OCR3AL 0x98
#define A_TCCR4A 0xA0
#define A_OCR4AL 0xA8
#define A_TWCR 0xBC
#define TWCR_TWINT 0x80
#define TWCR_TWSTA 0x20
#define TWCR_TWSTO 0x10
#define COMXA1 0x80
#define A_PCICR 0x68
#define A_PCIFR 0x3B
#define A_PCMSK2 0x6D
#define PCIE2_BIT 2
#define PCINT2_VECTOR 11             /* ATmega2560 datasheet table 14-1 */                  /* COMnA1: OCnA drives the pin (non-inverting PWM) */

typedef struct pin_t { uint16_t port, ddr; uint8_t bit; } pin_t;
/* Arduino Mega pins 22..53 (variants/mega/pins_arduino.h): the 32 valves. */
static const pin_t VALVE_PINS[32] = {
	{A_PORTA, A_DDRA, 0}, {A_PORTA, A_DDRA, 1}, {A_PORTA, A_DDRA, 2}, {A_PORTA, A_DDRA, 3},
	{A_PORTA, A_DDRA, 4}, {A_PORTA, A_DDRA, 5}, {A_PORTA, A_DDRA, 6}, {A_PORTA, A_DDRA, 7},
	{A_PORTC, A_DDRC, 7}, {A_PORTC, A_DDRC, 6}, {A_PORTC, A_DDRC, 5}, {A_PORTC, A_DDRC, 4},
	{A_PORTC, A_DDRC, 3}, {A_PORTC, A_DDRC, 2}, {A_PORTC, A_DDRC, 1}, {A_PORTC, A_DDRC, 0},
	{A_PORTD, A_DDRD, 7}, {A_PORTG, A_DDRG, 2}, {A_PORTG, A_DDRG, 1}, {A_PORTG, A_DDRG, 0},
	{A_PORTL, A_DDRL, 7}, {A_PORTL, A_DDRL, 6}, {A_PORTL, A_DDRL, 5}, {A_PORTL, A_DDRL, 4},
	{A_PORTL, A_DDRL, 3}, {A_PORTL, A_DDRL, 2}, {A_PORTL, A_DDRL, 1}, {A_PORTL, A_DDRL, 0},
	{A_PORTB, A_DDRB, 3}, {A_PORTB, A_DDRB, 2}, {A_PORTB, A_DDRB, 1}, {A_PORTB, A_DDRB, 0},
};
static const pin_t LEFT_PWM = {A_PORTE, A_DDRE, 3}, LEFT_DIR = {A_PORTG, A_DDRG, 5};    /* pins 5, 4 */
static const pin_t RIGHT_PWM = {A_PORTH, A_DDRH, 3}, RIGHT_DIR = {A_PORTH, A_DDRH, 4};  /* pins 6, 7 */

typedef struct queue_t { uint8_t b[QUEUE_BYTES]; size_t head, tail; } queue_t;

static avr_t *avr;
static i2c_chip_t chips[2];
static avr_irq_t *bus_irq;           /* [0] to the AVR's TWI input, [1] from its output */
static i2c_chip_t *selected;
static int selected_read, first_byte;
static int bus_held;
static avr_io_write_t twcr_write;
static void *twcr_param;
static queue_t host_rx, gps_rx;
static int uart_full[2];
static uint8_t board_tx[QUEUE_BYTES];
static size_t board_tx_len;
static unsigned long long board_bytes, host_bytes_seen;
static int pty_master = -1;
static long resets;
static int encoder_state[2];         /* Gray phase 0..3 per wheel */
static long long encoder_count[2];

static void die(const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fprintf(stderr, "agribot-fil: ");
	vfprintf(stderr, fmt, ap);
	fprintf(stderr, "\n");
	va_end(ap);
	exit(2);
}

/* simavr's messages go to stderr: stdout is the control channel. */
static void logger(avr_t *a, const int level, const char *fmt, va_list ap)
{
	(void)a;
	if (level <= LOG_ERROR)          /* 1.6 warns at every OCR write of timers 3 and 4 */
		vfprintf(stderr, fmt, ap);
}

/* ---- the I2C bus: both chips answer on it, by address ---- */
static void bus_from_avr(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq; (void)param;
	avr_twi_msg_irq_t m;
	m.u.v = value;
	if (m.u.twi.msg & TWI_COND_STOP)
		selected = NULL;
	if (m.u.twi.msg & TWI_COND_START) {
		selected = NULL;
		for (int i = 0; i < 2; i++) {
			if (chips[i].address == (m.u.twi.addr >> 1)) {
				selected = &chips[i];
				selected_read = m.u.twi.addr & 1;
				first_byte = 1;
				avr_raise_irq(bus_irq + 0, avr_twi_irq_msg(TWI_COND_ACK, m.u.twi.addr, 1));
			}
		}
		return;
	}
	if (!selected)
		return;                      /* nobody answers: the master sees NACK */
	if ((m.u.twi.msg & TWI_COND_WRITE) && !selected_read) {
		chip_write(selected, first_byte, m.u.twi.data);
		first_byte = 0;
		avr_raise_irq(bus_irq + 0, avr_twi_irq_msg(TWI_COND_ACK, m.u.twi.addr, 1));
	}
	if ((m.u.twi.msg & TWI_COND_READ) && selected_read)
		avr_raise_irq(bus_irq + 0, avr_twi_irq_msg(TWI_COND_READ, m.u.twi.addr, chip_read(selected)));
}

/* SDA held low: the TWI block cannot make a START, so no transfer ever completes (TWINT never rises). The
 * control register's writes are kept from the TWI model while held; reads of SDA as a GPIO see it low. */
static void twcr_hook(avr_t *a, avr_io_addr_t addr, uint8_t v, void *param)
{
	(void)param;
	if (!bus_held) {
		twcr_write(a, addr, v, twcr_param);
		return;
	}
	a->data[addr] = (uint8_t)(v & ~(TWCR_TWINT | TWCR_TWSTA | TWCR_TWSTO));
}

static void hold_bus(int held)
{
	if (held == bus_held)
		return;
	if (held) {
		/* a transfer in flight never finishes: the TWI model forgets it (TWEN off), TWINT stays low */
		twcr_write(avr, A_TWCR, 0, twcr_param);
		selected = NULL;
	}
	bus_held = held;
	avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), 1), held ? 0 : 1);   /* SDA = PD1 */
}

/* ---- UARTs ---- */
static void board_tx_byte(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq; (void)param;
	if (board_tx_len == sizeof(board_tx))
		die("board output overflow (controller not stepping in small enough steps)");
	board_tx[board_tx_len++] = (uint8_t)value;
}

static void uart_xon(avr_irq_t *irq, uint32_t value, void *param) { (void)irq; (void)value; uart_full[(long)param] = 0; }
static void uart_xoff(avr_irq_t *irq, uint32_t value, void *param) { (void)irq; (void)value; uart_full[(long)param] = 1; }

static void attach_uart(char name, long index)
{
	uint32_t flags = 0;
	avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS(name), &flags);
	flags &= ~AVR_UART_FLAG_STDIO;
	avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS(name), &flags);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_OUT_XON), uart_xon, (void *)index);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_OUT_XOFF), uart_xoff, (void *)index);
}

static void push(queue_t *q, const uint8_t *b, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		if ((q->head + 1) % QUEUE_BYTES == q->tail)
			die("input queue overflow");
		q->b[q->head] = b[i];
		q->head = (q->head + 1) % QUEUE_BYTES;
	}
}

static void feed_uart(queue_t *q, char name, long index)
{
	while (q->tail != q->head && !uart_full[index]) {
		avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_INPUT), q->b[q->tail]);
		q->tail = (q->tail + 1) % QUEUE_BYTES;
	}
}

/* The host's bytes up to the count it says it has written (they may still be in the pty's buffers). */
static void take_host_bytes(unsigned long long total)
{
	uint8_t buf[4096];
	while (host_bytes_seen < total) {
		struct pollfd p = {.fd = pty_master, .events = POLLIN};
		if (poll(&p, 1, HOST_WAIT_MS) <= 0)
			die("the host's bytes did not arrive (%llu of %llu)", host_bytes_seen, total);
		ssize_t n = read(pty_master, buf, sizeof(buf));
		if (n < 0 && errno != EAGAIN && errno != EINTR && errno != EIO)
			die("pty read: %s", strerror(errno));
		if (n > 0) {
			push(&host_rx, buf, (size_t)n);
			host_bytes_seen += (unsigned long long)n;
		}
	}
}

static void flush_board_bytes(void)
{
	size_t off = 0;
	while (off < board_tx_len) {
		ssize_t n = write(pty_master, board_tx + off, board_tx_len - off);
		if (n < 0) {
			if (errno == EAGAIN || errno == EINTR) {
				struct pollfd p = {.fd = pty_master, .events = POLLOUT};
				poll(&p, 1, HOST_WAIT_MS);
				continue;
			}
			die("pty write: %s", strerror(errno));
		}
		off += (size_t)n;
	}
	board_bytes += board_tx_len;
	board_tx_len = 0;
}

/* ---- encoders: x4 quadrature on PK0/PK1 (left A/B), PK2/PK3 (right A/B); forward = A leads B ---- */
static const uint8_t GRAY_AB[4] = {0x0, 0x2, 0x3, 0x1};   /* (A << 1) | B for phases 0..3 */

/* simavr 1.6 gives the 2560's port K the pin-change interrupt of port B (vector 9, PCIE0/PCIF0), so PCINT2 never
 * fires; the harness adds PCINT2 as the datasheet has it (section 15.2.5): an edge on a pin enabled in PCMSK2
 * sets PCIF2, serviced when PCIE2 is set. */
static avr_int_vector_t pcint2 = {
	.vector = PCINT2_VECTOR,
	.enable = {.reg = A_PCICR, .bit = PCIE2_BIT, .mask = 1},
	.raised = {.reg = A_PCIFR, .bit = PCIE2_BIT, .mask = 1},
};

static void encoder_output(int wheel)
{
	uint8_t ab = GRAY_AB[encoder_state[wheel]];
	uint8_t before = avr->data[A_PINK];
	avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('K'), 2 * wheel), (ab >> 1) & 1);
	avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('K'), 2 * wheel + 1), ab & 1);
	if ((before ^ avr->data[A_PINK]) & avr->data[A_PCMSK2])
		avr_raise_interrupt(avr, &pcint2);
}

static void encoder_step(int wheel, int dir)
{
	encoder_state[wheel] = (encoder_state[wheel] + (dir > 0 ? 1 : 3)) & 3;
	encoder_count[wheel] += dir;
	encoder_output(wheel);
}

/* ---- running ---- */
static avr_cycle_count_t sim_cycles;  /* monotonic over board resets */

/* A sleeping core jumps to the next cycle timer: this one ends the jump at the step's end, not beyond it. */
static avr_cycle_count_t wake_at_step_end(struct avr_t *core, avr_cycle_count_t when, void *param)
{
	(void)core; (void)when; (void)param;
	return 0;
}

/* simavr's default paces a sleeping core to the wall clock (usleep); the harness's time is the controller's. */
static void sleep_not(struct avr_t *core, avr_cycle_count_t how_long)
{
	(void)core; (void)how_long;
}

static void run_cycles(avr_cycle_count_t n)
{
	avr_cycle_count_t end = sim_cycles + n;
	while (sim_cycles < end) {
		if (host_rx.tail != host_rx.head)
			feed_uart(&host_rx, '0', 0);
		if (gps_rx.tail != gps_rx.head)
			feed_uart(&gps_rx, '1', 1);
		avr_cycle_count_t before = avr->cycle;
		if (avr->pc == 0 && before > 0)
			resets++;
		int sleeping = avr->state == cpu_Sleeping;
		if (sleeping)
			avr_cycle_timer_register(avr, end - sim_cycles, wake_at_step_end, NULL);
		int state = avr_run(avr);
		if (sleeping)
			avr_cycle_timer_cancel(avr, wake_at_step_end, NULL);
		if (state == cpu_Done || state == cpu_Crashed)
			die("the AVR stopped (state %d, pc 0x%x)", state, avr->pc);
		sim_cycles += avr->cycle >= before ? avr->cycle - before : avr->cycle;
	}
}

static void step(unsigned long dt_us, const long long ticks[2])
{
	avr_cycle_count_t total = (avr_cycle_count_t)dt_us * CYCLES_PER_US;
	long long todo[2] = {ticks[0] - encoder_count[0], ticks[1] - encoder_count[1]};
	long long n = llabs(todo[0]) > llabs(todo[1]) ? llabs(todo[0]) : llabs(todo[1]);
	/* the edges of this step spread evenly over it, both wheels on one grid of n + 1 slots */
	avr_cycle_count_t done = 0;
	long long given[2] = {0, 0};
	for (long long k = 1; k <= n; k++) {
		avr_cycle_count_t at = total * (avr_cycle_count_t)k / (avr_cycle_count_t)(n + 1);
		run_cycles(at - done);
		done = at;
		for (int w = 0; w < 2; w++) {
			long long want = todo[w] * k / n;
			while (given[w] != want) {
				int dir = want > given[w] ? 1 : -1;
				encoder_step(w, dir);
				given[w] += dir;
			}
		}
	}
	run_cycles(total - done);
}

static int pin_level(pin_t p)
{
	return (avr->data[p.ddr] >> p.bit) & (avr->data[p.port] >> p.bit) & 1;
}

/* What the H-bridge's PWM input sees: the timer's duty when the compare output drives the pin, else the pin. */
static int duty(pin_t p, uint16_t tccra, uint16_t ocr)
{
	if (!((avr->data[p.ddr] >> p.bit) & 1))
		return 0;                    /* input after a reset: the driver's pull-down holds it off */
	if (avr->data[tccra] & COMXA1)
		return avr->data[ocr];       /* 8-bit phase-correct PWM (the Arduino core's setting): TOP = 255 */
	return pin_level(p) ? 255 : 0;
}

static void sample_chips(const sensor_truth_t *t)
{
	for (int i = 0; i < 2; i++)
		chip_sample(&chips[i], t);
}

static unsigned parse_addr(const char *s)
{
	unsigned long v = strtoul(s, NULL, 0);
	if (v == 0 || v > 0x7F)
		die("bad I2C address '%s'", s);
	return (unsigned)v;
}

static int hexval(int c)
{
	if (c >= '0' && c <= '9') return c - '0';
	if (c >= 'a' && c <= 'f') return c - 'a' + 10;
	if (c >= 'A' && c <= 'F') return c - 'A' + 10;
	return -1;
}

int main(int argc, char **argv)
{
	if (argc < 2 || argc > 4)
		die("usage: agribot-fil <firmware.elf> [gyro_address] [accel_address]");
	unsigned gyro = argc > 2 ? parse_addr(argv[2]) : ITG3200_ADDR_AD0_LOW;
	unsigned accel = argc > 3 ? parse_addr(argv[3]) : ADXL345_ADDR_SDO_LOW;
	avr_global_logger_set(logger);
	elf_firmware_t fw;
	memset(&fw, 0, sizeof(fw));
	if (elf_read_firmware(argv[1], &fw) != 0)
		die("cannot read firmware %s", argv[1]);
	avr = avr_make_mcu_by_name(MCU);
	if (!avr)
		die("simavr has no %s", MCU);
	avr_init(avr);
	avr->frequency = F_CPU_HZ;
	avr->sleep = sleep_not;
	avr->log = LOG_ERROR;
	avr_load_firmware(avr, &fw);

	itg3200_init(&chips[0], (uint8_t)gyro);
	adxl345_init(&chips[1], (uint8_t)accel);
	static const char *bus_names[2] = {"8>sensors.out", "32<sensors.in"};
	bus_irq = avr_alloc_irq(&avr->irq_pool, 0, 2, bus_names);
	avr_irq_register_notify(bus_irq + 1, bus_from_avr, NULL);
	avr_connect_irq(bus_irq + 0, avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT));
	avr_connect_irq(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), bus_irq + 1);
	twcr_write = avr->io[AVR_DATA_TO_IO(A_TWCR)].w.c;
	twcr_param = avr->io[AVR_DATA_TO_IO(A_TWCR)].w.param;
	if (!twcr_write)
		die("simavr's TWI has no TWCR writer");
	avr->io[AVR_DATA_TO_IO(A_TWCR)].w.c = twcr_hook;
	avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), 1), 1);   /* SDA pulled up */
	avr_register_vector(avr, &pcint2);
	for (int w = 0; w < 2; w++)
		encoder_output(w);

	attach_uart('0', 0);
	attach_uart('1', 1);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), board_tx_byte, NULL);

	int slave;
	char name[256];
	if (openpty(&pty_master, &slave, name, NULL, NULL) != 0)
		die("openpty: %s", strerror(errno));
	struct termios tio;
	tcgetattr(slave, &tio);
	cfmakeraw(&tio);
	tcsetattr(slave, TCSANOW, &tio);
	/* the slave stays open here too: the host may close and reopen it without the master seeing a hang-up */
	fcntl(pty_master, F_SETFL, fcntl(pty_master, F_GETFL) | O_NONBLOCK);
	printf("PTY %s\n", name);
	fflush(stdout);

	char line[8192];
	sensor_truth_t truth = {.specific_force_g = {0, 0, 1}, .temperature_c = 25};
	while (fgets(line, sizeof(line), stdin)) {
		if (line[0] == 'Q')
			break;
		if (line[0] == 'G') {
			uint8_t b[4096];
			size_t n = 0;
			for (const char *p = line + 1; *p && n < sizeof(b);) {
				int hi = hexval(p[0]), lo = hi >= 0 ? hexval(p[1]) : -1;
				if (hi < 0 || lo < 0) { p++; continue; }
				b[n++] = (uint8_t)(hi << 4 | lo);
				p += 2;
			}
			push(&gps_rx, b, n);
			continue;
		}
		if (line[0] != 'S')
			die("unknown command '%c'", line[0]);
		unsigned long dt_us;
		unsigned long long host_total;
		long long ticks[2];
		int held;
		if (sscanf(line + 1, "%lu %llu %lf %lf %lf %lf %lf %lf %lf %lld %lld %d", &dt_us, &host_total,
		           &truth.rate_dps[0], &truth.rate_dps[1], &truth.rate_dps[2], &truth.specific_force_g[0],
		           &truth.specific_force_g[1], &truth.specific_force_g[2], &truth.temperature_c, &ticks[0],
		           &ticks[1], &held) != 12)
			die("bad step command: %s", line);
		take_host_bytes(host_total);
		hold_bus(held);
		sample_chips(&truth);
		step(dt_us, ticks);
		flush_board_bytes();
		uint32_t valves = 0;
		for (int v = 0; v < 32; v++)
			valves |= (uint32_t)pin_level(VALVE_PINS[v]) << v;
		printf("R %llu %d %d %d %d %u %ld %llu\n", (unsigned long long)(sim_cycles / CYCLES_PER_US),
		       duty(LEFT_PWM, A_TCCR3A, A_OCR3AL), pin_level(LEFT_DIR), duty(RIGHT_PWM, A_TCCR4A, A_OCR4AL),
		       pin_level(RIGHT_DIR), valves, resets, board_bytes);
		fflush(stdout);
	}
	return 0;
}
