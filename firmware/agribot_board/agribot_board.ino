// agribot board firmware: the board side of docs/arduino-protocol.md (version 3).
//
// Target: Arduino Mega 2560 (Serial = host over USB at 115200 baud, Serial1 = GPS receiver at 38400 baud).
// Sensors on I2C (Wire): ITG-3200 gyro at 0x68 (AD0 low) or 0x69 (AD0 high, most breakouts), ADXL345
// accelerometer at 0x53 (SDO low) or 0x1D (SDO high), axes mounted along the body (x forward, y left, z up).
// Both are 3.3 V parts: see docs/hal.md for the level shifting. Two H-bridge channels drive the left and right
// wheel pairs; 32 MOSFETs (low-side drivers, e.g. four ULN2803 or TPIC6B273) switch the spray valves on pins
// 22..53: valve i = section (i / 2) with the broad-leaf (even i) or the grass herbicide (odd i), the host's
// NozzleParams.valve(). Two quadrature wheel encoders on A8..A11 (pin-change interrupts) count ticks.
//
// Built by `make firmware` (firmware/Makefile, Debian's avr-gcc and Arduino core) and run unmodified in the
// simavr harness (firmware/fil/) by the firmware tests.

#include <Wire.h>
#include <avr/eeprom.h>
#include <avr/sleep.h>
#include <avr/wdt.h>
#include <util/atomic.h>

// ---- protocol (must match docs/arduino-protocol.md) ----
const uint8_t SYNC0 = 0xAA, SYNC1 = 0x55;
const uint8_t MAX_PAYLOAD = 96;
const uint8_t MSG_IMU = 0x01, MSG_GPS_NMEA = 0x02, MSG_STATUS = 0x03, MSG_ENCODER = 0x04, MSG_DRIVE = 0x10,
              MSG_SPRAY = 0x11;
const uint8_t IMU_PAYLOAD = 18, STATUS_PAYLOAD = 11, ENCODER_PAYLOAD = 12, DRIVE_PAYLOAD = 4,
              SPRAY_PAYLOAD = 6;                 // SPRAY: u32 mask, u16 ms
const uint8_t FLAG_IMU_OK = 0x01, FLAG_GPS_SEEN = 0x02, FLAG_WATCHDOG = 0x04;
// 38400, not the receivers' usual 9600: a 5 Hz RMC+VTG+GGA stream is about 980 B/s, more than 9600 baud carries
// (960 B/s), so at 9600 the fixes fall ever further behind (found in the simavr harness). Set the receiver to it.
const long HOST_BAUD = 115200, GPS_BAUD = 38400;
const unsigned long IMU_PERIOD_US = 10000UL;     // 100 Hz
const uint8_t IMU_TICKS_PER_ENCODER = 2;         // ENCODER frames at 50 Hz, after every second IMU tick
const unsigned long STATUS_PERIOD_MS = 1000UL;
const unsigned long WATCHDOG_MS = 500UL;         // motors stop without a DRIVE frame for this long
const unsigned long GPS_SEEN_MS = 1000UL;
const int16_t FULL_SCALE_PERMILLE = 1000;

// ---- I2C robustness ----
// A transfer that has not finished in this long is abandoned and the TWI block reset (Wire's own timeout): a
// 14-byte burst at 400 kHz takes about 0.4 ms.
const uint32_t WIRE_TIMEOUT_US = 3000UL;
const uint8_t I2C_TRIES = 3;                     // a read is retried before the sample counts as failed
const unsigned long IMU_RETRY_MS = 100UL;        // a lost IMU is looked for again this often
// A bus that stays stuck (SDA held low after the recovery clocks) this long is handed to the hardware watchdog:
// a board reset is the one complete re-initialisation of the TWI block and both sensors. Motors stop first.
const unsigned long BUS_STUCK_RESET_MS = 300UL;
const uint8_t RECOVERY_CLOCKS = 9;               // enough for a slave to finish any byte it was sending
const uint8_t RECOVERY_HALF_PERIOD_US = 5;       // 100 kHz

// ---- sensors ----
const uint8_t ITG3200_ADDR_LOW = 0x68, ITG3200_ADDR_HIGH = 0x69, ITG_WHO_AM_I = 0x00, ITG_SMPLRT_DIV = 0x15,
              ITG_DLPF_FS = 0x16, ITG_TEMP_OUT_H = 0x1B, ITG_PWR_MGM = 0x3E;
const uint8_t ITG_ID_MASK = 0x7E;                // WHO_AM_I bits 6..1 hold 0x68 whatever AD0 is
const uint8_t ITG_FS_2000DPS = 0x18;             // FS_SEL = 3: 14.375 LSB per deg/s
const uint8_t ITG_DLPF_42HZ = 0x03;              // DLPF_CFG = 3, internal sample rate 1 kHz
const uint8_t ITG_DIV_100HZ = 9;                 // 1 kHz / (9 + 1)
const uint8_t ITG_CLK_PLL_X = 0x01;
const uint8_t ADXL345_ADDR_LOW = 0x53, ADXL345_ADDR_HIGH = 0x1D, ADXL_DEVID = 0x00, ADXL_BW_RATE = 0x2C,
              ADXL_POWER_CTL = 0x2D, ADXL_DATA_FORMAT = 0x31, ADXL_DATAX0 = 0x32;
const uint8_t ADXL_DEVID_VALUE = 0xE5, ADXL_RATE_100HZ = 0x0A, ADXL_MEASURE = 0x08,
              ADXL_FULL_RES_16G = 0x0B;          // FULL_RES | range +-16 g: 3.9 mg per LSB

// ---- pins ----
const uint8_t PIN_LEFT_PWM = 5, PIN_LEFT_DIR = 4, PIN_RIGHT_PWM = 6, PIN_RIGHT_DIR = 7;
const uint8_t VALVES = 32;                       // the SPRAY mask's bits
const uint8_t PIN_FIRST_VALVE = 22;              // Mega pins 22..53: valve i on pin 22 + i
const int PWM_MAX = 255;
// Encoders on port K (A8 = PK0 left A, A9 = PK1 left B, A10 = PK2 right A, A11 = PK3 right B): one pin-change
// interrupt sees every edge of all four lines (x4 decoding). Pins 2/3/18/19 are not enough: 18/19 are Serial1.
const uint8_t PIN_ENC_LEFT_A = A8, PIN_ENC_LEFT_B = A9, PIN_ENC_RIGHT_A = A10, PIN_ENC_RIGHT_B = A11;
const uint8_t ENC_PINS_MASK = 0x0F;

uint8_t txSeq = 0;
bool imuOk = false;
bool watchdogStopped = true;
uint16_t rxBadFrames = 0;
int16_t leftPermille = 0, rightPermille = 0;
unsigned long lastDriveMs = 0, lastGpsMs = 0, lastStatusMs = 0, lastImuTryMs = 0;
unsigned long busStuckSinceMs = 0;
bool busStuck = false;
uint8_t imuTicks = 0;
uint8_t itgAddr = ITG3200_ADDR_LOW, adxlAddr = ADXL345_ADDR_LOW;
unsigned long valveCloseMs[VALVES];
bool valveOpen[VALVES];

// Kept over the reset, in EEPROM (SRAM would do on the chip, which keeps it over a watchdog reset, but not in
// simavr, which clears it): a board that has already reset once for a stuck bus does not reset again until the
// IMU has answered (it keeps retrying), so a bus that stays held cannot make it reset in a loop. Written once per
// held bus and once when it is freed: no EEPROM wear to speak of.
uint8_t busResetMarker EEMEM;
const uint8_t BUS_RESET_MARK = 0xB5;
bool busResetDone = false;

// The watchdog stays enabled (at its shortest period) over a watchdog reset: it must be switched off before
// the C start-up code and setup() run, or the board resets again and again.
uint8_t resetFlags __attribute__((section(".noinit")));
void earlyWatchdogOff() __attribute__((naked, used, section(".init3")));
void earlyWatchdogOff() {
  resetFlags = MCUSR;
  MCUSR = 0;
  wdt_disable();
}

volatile int32_t encLeft = 0, encRight = 0;
volatile uint8_t encLast = 0;
// Quadrature x4: index (previous AB << 2) | current AB, with AB = (A << 1) | B. Forward (A leads B) is
// 00 -> 10 -> 11 -> 01 -> 00 and counts up; a skipped state (both lines changed) counts nothing.
const int8_t QDEC[16] = {0, -1, +1, 0, +1, 0, 0, -1, -1, 0, 0, +1, 0, +1, -1, 0};

// Timer 5 paces the IMU: a compare match every IMU_PERIOD_US (CTC, 16 MHz / 8, 20000 counts: the crystal's own
// 10 ms) marks a sample due and wakes the idle core (idle() below) just then. Counted, not flagged: a loop pass
// held up by I2C retries catches up a tick per pass, as the old micros() schedule did.
const uint8_t IMU_TIMER_PRESCALE = 8;
volatile uint8_t imuDue = 0;

ISR(TIMER5_COMPA_vect) {
  if (imuDue < 255) imuDue++;
}

void startImuTimer() {
  // init() set timer 5 up for PWM on pins 44..46 (valves here, plain outputs): taken over whole.
  TCCR5B = 0;
  TCCR5A = 0;
  TCNT5 = 0;
  OCR5A = (uint16_t)(F_CPU / IMU_TIMER_PRESCALE / 1000000UL * IMU_PERIOD_US - 1);
  TIFR5 = _BV(OCF5A);
  TIMSK5 = _BV(OCIE5A);
  TCCR5B = _BV(WGM52) | _BV(CS51);
}

bool takeImuTick() {
  bool due;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    due = imuDue > 0;
    if (due) imuDue--;
  }
  return due;
}

ISR(PCINT2_vect) {
  uint8_t now = PINK & ENC_PINS_MASK;
  uint8_t last = encLast;
  // PK0 = left A, PK1 = left B: AB = (A << 1) | B.
  uint8_t lPrev = ((last & 1) << 1) | ((last >> 1) & 1), lNow = ((now & 1) << 1) | ((now >> 1) & 1);
  uint8_t rPrev = (((last >> 2) & 1) << 1) | ((last >> 3) & 1), rNow = (((now >> 2) & 1) << 1) | ((now >> 3) & 1);
  encLeft += QDEC[(lPrev << 2) | lNow];
  encRight += QDEC[(rPrev << 2) | rNow];
  encLast = now;
}

// CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF ("123456789" -> 0x29B1).
uint16_t crc16(uint16_t crc, uint8_t b) {
  crc ^= (uint16_t)b << 8;
  for (uint8_t i = 0; i < 8; i++) crc = (crc & 0x8000) ? (crc << 1) ^ 0x1021 : (crc << 1);
  return crc;
}

void sendFrame(uint8_t type, const uint8_t *payload, uint8_t len) {
  uint8_t header[5] = {SYNC0, SYNC1, len, type, txSeq++};
  uint16_t crc = 0xFFFF;
  for (uint8_t i = 2; i < 5; i++) crc = crc16(crc, header[i]);
  for (uint8_t i = 0; i < len; i++) crc = crc16(crc, payload[i]);
  Serial.write(header, 5);
  Serial.write(payload, len);
  Serial.write((uint8_t)(crc & 0xFF));
  Serial.write((uint8_t)(crc >> 8));
}

void put16(uint8_t *p, int16_t v) { p[0] = v & 0xFF; p[1] = (v >> 8) & 0xFF; }
void put32(uint8_t *p, uint32_t v) { for (uint8_t i = 0; i < 4; i++) p[i] = (v >> (8 * i)) & 0xFF; }
int16_t get16(const uint8_t *p) { return (int16_t)(p[0] | ((uint16_t)p[1] << 8)); }
uint32_t get32(const uint8_t *p) {
  uint32_t v = 0;
  for (uint8_t i = 0; i < 4; i++) v |= (uint32_t)p[i] << (8 * i);
  return v;
}

void startWire() {
  Wire.begin();
  Wire.setClock(400000UL);                       // both chips support fast-mode I2C
  Wire.setWireTimeout(WIRE_TIMEOUT_US, true);    // true: reset the TWI block after a timeout
}

bool writeReg(uint8_t addr, uint8_t reg, uint8_t value) {
  for (uint8_t t = 0; t < I2C_TRIES; t++) {
    Wire.beginTransmission(addr);
    Wire.write(reg);
    Wire.write(value);
    if (Wire.endTransmission() == 0) return true;
  }
  return false;
}

bool readOnce(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t n) {
  Wire.beginTransmission(addr);
  Wire.write(reg);
  if (Wire.endTransmission(false) != 0) return false;
  if (Wire.requestFrom(addr, n) != n) return false;
  for (uint8_t i = 0; i < n; i++) buf[i] = Wire.read();
  return true;
}

bool readRegs(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t n) {
  for (uint8_t t = 0; t < I2C_TRIES; t++) {
    if (readOnce(addr, reg, buf, n)) return true;
  }
  return false;
}

// Bus recovery (NXP UM10204 3.1.16): a slave stuck in the middle of a byte holds SDA low; clocking SCL until it
// lets go, then a STOP, frees the bus. Returns whether SDA is high (the bus free) afterwards.
bool recoverBus() {
  Wire.end();
  pinMode(SDA, INPUT_PULLUP);
  pinMode(SCL, INPUT_PULLUP);
  for (uint8_t i = 0; i < RECOVERY_CLOCKS && digitalRead(SDA) == LOW; i++) {
    pinMode(SCL, OUTPUT);
    digitalWrite(SCL, LOW);
    delayMicroseconds(RECOVERY_HALF_PERIOD_US);
    pinMode(SCL, INPUT_PULLUP);
    delayMicroseconds(RECOVERY_HALF_PERIOD_US);
  }
  bool free = digitalRead(SDA) == HIGH;
  if (free) {                                    // STOP: SDA rises while SCL is high
    pinMode(SDA, OUTPUT);
    digitalWrite(SDA, LOW);
    delayMicroseconds(RECOVERY_HALF_PERIOD_US);
    pinMode(SDA, INPUT_PULLUP);
    delayMicroseconds(RECOVERY_HALF_PERIOD_US);
  }
  startWire();
  return free;
}

bool findGyro() {
  const uint8_t candidates[2] = {ITG3200_ADDR_LOW, ITG3200_ADDR_HIGH};
  for (uint8_t i = 0; i < 2; i++) {
    uint8_t id = 0;
    if (readRegs(candidates[i], ITG_WHO_AM_I, &id, 1) && (id & ITG_ID_MASK) == ITG3200_ADDR_LOW) {
      itgAddr = candidates[i];
      return true;
    }
  }
  return false;
}

bool findAccel() {
  const uint8_t candidates[2] = {ADXL345_ADDR_LOW, ADXL345_ADDR_HIGH};
  for (uint8_t i = 0; i < 2; i++) {
    uint8_t id = 0;
    if (readRegs(candidates[i], ADXL_DEVID, &id, 1) && id == ADXL_DEVID_VALUE) {
      adxlAddr = candidates[i];
      return true;
    }
  }
  return false;
}

bool setupImu() {
  bool itg = findGyro() && writeReg(itgAddr, ITG_PWR_MGM, ITG_CLK_PLL_X) &&
             writeReg(itgAddr, ITG_SMPLRT_DIV, ITG_DIV_100HZ) &&
             writeReg(itgAddr, ITG_DLPF_FS, ITG_FS_2000DPS | ITG_DLPF_42HZ);
  bool adxl = findAccel() && writeReg(adxlAddr, ADXL_BW_RATE, ADXL_RATE_100HZ) &&
              writeReg(adxlAddr, ADXL_DATA_FORMAT, ADXL_FULL_RES_16G) &&
              writeReg(adxlAddr, ADXL_POWER_CTL, ADXL_MEASURE);
  return itg && adxl;
}

bool sendImu(uint32_t tUs) {
  uint8_t g[8], a[6], p[IMU_PAYLOAD];
  // ITG-3200: TEMP_OUT_H..GYRO_ZOUT_L in one burst, big-endian. ADXL345: DATAX0..DATAZ1, little-endian.
  if (!readRegs(itgAddr, ITG_TEMP_OUT_H, g, 8) || !readRegs(adxlAddr, ADXL_DATAX0, a, 6)) return false;
  put32(p, tUs);
  for (uint8_t i = 0; i < 3; i++) put16(p + 4 + 2 * i, (int16_t)((g[2 + 2 * i] << 8) | g[3 + 2 * i]));
  for (uint8_t i = 0; i < 3; i++) put16(p + 10 + 2 * i, (int16_t)(a[2 * i] | (a[2 * i + 1] << 8)));
  put16(p + 16, (int16_t)((g[0] << 8) | g[1]));
  sendFrame(MSG_IMU, p, IMU_PAYLOAD);
  return true;
}

void sendEncoders(uint32_t tUs) {
  int32_t left, right;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    left = encLeft;
    right = encRight;
  }
  uint8_t p[ENCODER_PAYLOAD];
  put32(p, tUs);
  put32(p + 4, (uint32_t)left);
  put32(p + 8, (uint32_t)right);
  sendFrame(MSG_ENCODER, p, ENCODER_PAYLOAD);
}

void setMotor(uint8_t pwmPin, uint8_t dirPin, int16_t permille) {
  permille = constrain(permille, -FULL_SCALE_PERMILLE, FULL_SCALE_PERMILLE);
  digitalWrite(dirPin, permille >= 0 ? HIGH : LOW);
  analogWrite(pwmPin, (int)((long)abs(permille) * PWM_MAX / FULL_SCALE_PERMILLE));
}

void applyDrive(int16_t left, int16_t right) {
  leftPermille = left;
  rightPermille = right;
  setMotor(PIN_LEFT_PWM, PIN_LEFT_DIR, left);
  setMotor(PIN_RIGHT_PWM, PIN_RIGHT_DIR, right);
}

void handleFrame(uint8_t type, const uint8_t *p, uint8_t len) {
  if (type == MSG_DRIVE && len == DRIVE_PAYLOAD) {
    lastDriveMs = millis();
    watchdogStopped = false;
    applyDrive(get16(p), get16(p + 2));
  } else if (type == MSG_SPRAY && len == SPRAY_PAYLOAD) {
    // Only the valves in the mask change: each section's valves are timed on their own by the host.
    uint32_t mask = get32(p);
    uint16_t openMs = p[4] | ((uint16_t)p[5] << 8);
    unsigned long now = millis();
    for (uint8_t v = 0; v < VALVES; v++) {
      if (!((mask >> v) & 1UL)) continue;
      bool on = openMs > 0;
      valveOpen[v] = on;
      valveCloseMs[v] = now + openMs;
      digitalWrite(PIN_FIRST_VALVE + v, on ? HIGH : LOW);
    }
  }
}

// Receiver: the same resync rule as the host (drop one byte after any failure and search again) needs the bytes
// kept, so frames are collected in a buffer and re-scanned from its second byte on failure.
uint8_t rxBuf[5 + MAX_PAYLOAD + 2];
uint8_t rxLen = 0;

bool knownLength(uint8_t type, uint8_t len) {
  if (type == MSG_DRIVE) return len == DRIVE_PAYLOAD;
  if (type == MSG_SPRAY) return len == SPRAY_PAYLOAD;
  return len <= MAX_PAYLOAD;
}

void dropOne() {
  memmove(rxBuf, rxBuf + 1, --rxLen);
}

void receive(uint8_t b) {
  rxBuf[rxLen++] = b;
  while (rxLen > 0) {
    if (rxBuf[0] != SYNC0) { dropOne(); continue; }
    if (rxLen < 2) return;
    if (rxBuf[1] != SYNC1) { dropOne(); continue; }
    if (rxLen < 5) return;
    uint8_t len = rxBuf[2], type = rxBuf[3];
    if (!knownLength(type, len)) { rxBadFrames++; dropOne(); continue; }
    uint8_t total = 5 + len + 2;
    if (rxLen < total) return;
    uint16_t crc = 0xFFFF;
    for (uint8_t i = 2; i < 5 + len; i++) crc = crc16(crc, rxBuf[i]);
    if ((rxBuf[5 + len] | ((uint16_t)rxBuf[6 + len] << 8)) != crc) { rxBadFrames++; dropOne(); continue; }
    handleFrame(type, rxBuf + 5, len);
    rxLen -= total;
    memmove(rxBuf, rxBuf + total, rxLen);
  }
}

// GPS pass-through: a line buffer flushed at LF or when full, so one frame carries at most one sentence.
uint8_t gpsBuf[82];
uint8_t gpsLen = 0;

void pollGps() {
  while (Serial1.available()) {
    uint8_t c = Serial1.read();
    lastGpsMs = millis();
    gpsBuf[gpsLen++] = c;
    if (c == '\n' || gpsLen == sizeof(gpsBuf)) {
      sendFrame(MSG_GPS_NMEA, gpsBuf, gpsLen);
      gpsLen = 0;
    }
  }
}

void sendStatus(unsigned long now) {
  uint8_t p[STATUS_PAYLOAD];
  uint8_t flags = (imuOk ? FLAG_IMU_OK : 0) | (now - lastGpsMs < GPS_SEEN_MS && lastGpsMs ? FLAG_GPS_SEEN : 0) |
                  (watchdogStopped ? FLAG_WATCHDOG : 0);
  put32(p, now);
  p[4] = flags;
  put16(p + 5, (int16_t)rxBadFrames);
  put16(p + 7, leftPermille);
  put16(p + 9, rightPermille);
  sendFrame(MSG_STATUS, p, STATUS_PAYLOAD);
}

// The IMU lost: look for it again every IMU_RETRY_MS, after the bus-recovery clocks if the last transfers timed
// out. Transfers that still time out for BUS_STUCK_RESET_MS stop the motors and let the hardware watchdog reset
// the board (once per held bus: after that reset it keeps retrying).
void reviveImu(unsigned long now) {
  if (now - lastImuTryMs < IMU_RETRY_MS) return;
  lastImuTryMs = now;
  if (Wire.getWireTimeoutFlag()) {
    Wire.clearWireTimeoutFlag();
    recoverBus();
  }
  imuOk = setupImu();
  bool stuck = !imuOk && Wire.getWireTimeoutFlag();
  if (!stuck) {
    busStuck = false;
    if (imuOk && busResetDone) {                 // the bus is back: a later hold may reset the board again
      busResetDone = false;
      eeprom_update_byte(&busResetMarker, 0);
    }
    return;
  }
  if (!busStuck) {
    busStuck = true;
    busStuckSinceMs = now;
  } else if (!busResetDone && now - busStuckSinceMs >= BUS_STUCK_RESET_MS) {
    applyDrive(0, 0);
    eeprom_update_byte(&busResetMarker, BUS_RESET_MARK);
    for (;;) {}                                  // no wdt_reset(): the watchdog resets the board
  }
}

void setup() {
  // A power-on (or brown-out, external) reset clears the marker; only a watchdog reset keeps it.
  busResetDone = (resetFlags & _BV(WDRF)) && eeprom_read_byte(&busResetMarker) == BUS_RESET_MARK;
  if (!busResetDone) eeprom_update_byte(&busResetMarker, 0);
  pinMode(PIN_LEFT_PWM, OUTPUT); pinMode(PIN_LEFT_DIR, OUTPUT);
  pinMode(PIN_RIGHT_PWM, OUTPUT); pinMode(PIN_RIGHT_DIR, OUTPUT);
  for (uint8_t v = 0; v < VALVES; v++) {
    pinMode(PIN_FIRST_VALVE + v, OUTPUT);
    digitalWrite(PIN_FIRST_VALVE + v, LOW);
    valveOpen[v] = false;
    valveCloseMs[v] = 0;
  }
  applyDrive(0, 0);
  pinMode(PIN_ENC_LEFT_A, INPUT_PULLUP); pinMode(PIN_ENC_LEFT_B, INPUT_PULLUP);
  pinMode(PIN_ENC_RIGHT_A, INPUT_PULLUP); pinMode(PIN_ENC_RIGHT_B, INPUT_PULLUP);
  encLast = PINK & ENC_PINS_MASK;
  PCMSK2 |= ENC_PINS_MASK;
  PCICR |= _BV(PCIE2);
  Serial.begin(HOST_BAUD);
  Serial1.begin(GPS_BAUD);
  startWire();
  imuOk = setupImu();
  lastImuTryMs = millis();
  startImuTimer();
  // 250 ms: far above the longest loop pass (a few ms even with every I2C transfer timing out), well inside the
  // 500 ms the drive watchdog promises.
  wdt_enable(WDTO_250MS);
}

// Nothing to do until the next interrupt: the IMU's tick (timer 5), timer 0's millisecond tick (the watchdogs and
// valves read millis()), a byte from the host or the GPS, an encoder edge, the UART's transmit buffer emptying.
// Idle sleep keeps the timers, UARTs and pin-change interrupts running (and saves a little power); simavr skips a
// sleeping core's cycles in jumps, which cut the firmware-in-the-loop harness's CPU time 1.64x. Interrupts are off
// from the test to the SLEEP instruction (sei takes effect one instruction late), so whatever arrives in between
// wakes the core at once instead of at the next tick.
static void idle() {
  set_sleep_mode(SLEEP_MODE_IDLE);
  cli();
  if (!imuDue && !Serial.available() && !Serial1.available()) {
    sleep_enable();
    sei();
    sleep_cpu();
    sleep_disable();
  }
  sei();
}

void loop() {
  wdt_reset();
  unsigned long nowUs = micros(), now = millis();
  if (takeImuTick()) {
    if (imuOk) imuOk = sendImu(nowUs);
    if (++imuTicks >= IMU_TICKS_PER_ENCODER) {
      imuTicks = 0;
      sendEncoders(nowUs);
    }
  }
  if (!imuOk) reviveImu(now);
  while (Serial.available()) receive(Serial.read());
  pollGps();
  // millis() again, not `now`: a DRIVE frame handled above is stamped later than `now`, and `now - lastDriveMs`
  // would wrap to a huge value and stop the motors at once (found in simavr, where a slow I2C retry made it happen
  // at every frame).
  now = millis();
  if (!watchdogStopped && now - lastDriveMs >= WATCHDOG_MS) {
    watchdogStopped = true;
    applyDrive(0, 0);
  }
  for (uint8_t v = 0; v < VALVES; v++) {
    if (valveOpen[v] && (long)(now - valveCloseMs[v]) >= 0) {
      valveOpen[v] = false;
      digitalWrite(PIN_FIRST_VALVE + v, LOW);
    }
  }
  if (now - lastStatusMs >= STATUS_PERIOD_MS) {
    lastStatusMs = now;
    sendStatus(now);
  }
  idle();
}
