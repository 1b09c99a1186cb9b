// agribot board firmware: the board side of docs/arduino-protocol.md (version 2).
//
// Target: Arduino Mega 2560 (Serial = host over USB at 115200 baud, Serial1 = GPS receiver at 9600 baud).
// Sensors on I2C (Wire): ITG-3200 gyro at 0x68, ADXL345 accelerometer at 0x53, axes mounted along the body
// (x forward, y left, z up). Two H-bridge channels drive the left and right wheel pairs; 32 MOSFETs (low-side
// drivers, e.g. four ULN2803 or TPIC6B273) switch the spray valves on pins 22..53: valve i = section (i / 2) with
// the broad-leaf (even i) or the grass herbicide (odd i), the host's NozzleParams.valve().
//
// Not compiled in this repository's CI (no Arduino toolchain there): it is kept faithful to the protocol
// document and to the Python codec (agritwin/hal/protocol.py), whose tests pin the byte layout and CRC.

#include <Wire.h>

// ---- protocol (must match docs/arduino-protocol.md) ----
const uint8_t SYNC0 = 0xAA, SYNC1 = 0x55;
const uint8_t MAX_PAYLOAD = 96;
const uint8_t MSG_IMU = 0x01, MSG_GPS_NMEA = 0x02, MSG_STATUS = 0x03, MSG_DRIVE = 0x10, MSG_SPRAY = 0x11;
const uint8_t IMU_PAYLOAD = 18, STATUS_PAYLOAD = 11, DRIVE_PAYLOAD = 4, SPRAY_PAYLOAD = 6;  // SPRAY: u32 mask, u16 ms
const uint8_t FLAG_IMU_OK = 0x01, FLAG_GPS_SEEN = 0x02, FLAG_WATCHDOG = 0x04;
const long HOST_BAUD = 115200, GPS_BAUD = 9600;
const unsigned long IMU_PERIOD_US = 10000UL;     // 100 Hz
const unsigned long STATUS_PERIOD_MS = 1000UL;
const unsigned long WATCHDOG_MS = 500UL;         // motors stop without a DRIVE frame for this long
const unsigned long GPS_SEEN_MS = 1000UL;
const int16_t FULL_SCALE_PERMILLE = 1000;

// ---- sensors ----
const uint8_t ITG3200_ADDR = 0x68, ITG_WHO_AM_I = 0x00, ITG_SMPLRT_DIV = 0x15, ITG_DLPF_FS = 0x16,
              ITG_TEMP_OUT_H = 0x1B, ITG_PWR_MGM = 0x3E;
const uint8_t ITG_FS_2000DPS = 0x18;             // FS_SEL = 3: 14.375 LSB per deg/s
const uint8_t ITG_DLPF_42HZ = 0x03;              // DLPF_CFG = 3, internal sample rate 1 kHz
const uint8_t ITG_DIV_100HZ = 9;                 // 1 kHz / (9 + 1)
const uint8_t ITG_CLK_PLL_X = 0x01;
const uint8_t ADXL345_ADDR = 0x53, ADXL_DEVID = 0x00, ADXL_BW_RATE = 0x2C, ADXL_POWER_CTL = 0x2D,
              ADXL_DATA_FORMAT = 0x31, ADXL_DATAX0 = 0x32;
const uint8_t ADXL_DEVID_VALUE = 0xE5, ADXL_RATE_100HZ = 0x0A, ADXL_MEASURE = 0x08,
              ADXL_FULL_RES_16G = 0x0B;          // FULL_RES | range +-16 g: 3.9 mg per LSB

// ---- pins ----
const uint8_t PIN_LEFT_PWM = 5, PIN_LEFT_DIR = 4, PIN_RIGHT_PWM = 6, PIN_RIGHT_DIR = 7;
const uint8_t VALVES = 32;                       // the SPRAY mask's bits
const uint8_t PIN_FIRST_VALVE = 22;              // Mega pins 22..53: valve i on pin 22 + i
const int PWM_MAX = 255;

uint8_t txSeq = 0;
bool imuOk = false;
bool watchdogStopped = true;
uint16_t rxBadFrames = 0;
int16_t leftPermille = 0, rightPermille = 0;
unsigned long lastDriveMs = 0, lastGpsMs = 0, lastStatusMs = 0, nextImuUs = 0;
unsigned long valveCloseMs[VALVES];
bool valveOpen[VALVES];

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

void writeReg(uint8_t addr, uint8_t reg, uint8_t value) {
  Wire.beginTransmission(addr);
  Wire.write(reg);
  Wire.write(value);
  Wire.endTransmission();
}

bool readRegs(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t n) {
  Wire.beginTransmission(addr);
  Wire.write(reg);
  if (Wire.endTransmission(false) != 0) return false;
  if (Wire.requestFrom(addr, n) != n) return false;
  for (uint8_t i = 0; i < n; i++) buf[i] = Wire.read();
  return true;
}

bool setupImu() {
  uint8_t id = 0;
  bool itg = readRegs(ITG3200_ADDR, ITG_WHO_AM_I, &id, 1) && ((id & 0x7E) == ITG3200_ADDR);
  if (itg) {
    writeReg(ITG3200_ADDR, ITG_PWR_MGM, ITG_CLK_PLL_X);
    writeReg(ITG3200_ADDR, ITG_SMPLRT_DIV, ITG_DIV_100HZ);
    writeReg(ITG3200_ADDR, ITG_DLPF_FS, ITG_FS_2000DPS | ITG_DLPF_42HZ);
  }
  bool adxl = readRegs(ADXL345_ADDR, ADXL_DEVID, &id, 1) && id == ADXL_DEVID_VALUE;
  if (adxl) {
    writeReg(ADXL345_ADDR, ADXL_BW_RATE, ADXL_RATE_100HZ);
    writeReg(ADXL345_ADDR, ADXL_DATA_FORMAT, ADXL_FULL_RES_16G);
    writeReg(ADXL345_ADDR, ADXL_POWER_CTL, ADXL_MEASURE);
  }
  return itg && adxl;
}

void sendImu(uint32_t tUs) {
  uint8_t g[8], a[6], p[IMU_PAYLOAD];
  // ITG-3200: TEMP_OUT_H..GYRO_ZOUT_L in one burst, big-endian. ADXL345: DATAX0..DATAZ1, little-endian.
  if (!readRegs(ITG3200_ADDR, ITG_TEMP_OUT_H, g, 8) || !readRegs(ADXL345_ADDR, ADXL_DATAX0, a, 6)) {
    imuOk = false;
    return;
  }
  put32(p, tUs);
  for (uint8_t i = 0; i < 3; i++) put16(p + 4 + 2 * i, (int16_t)((g[2 + 2 * i] << 8) | g[3 + 2 * i]));
  for (uint8_t i = 0; i < 3; i++) put16(p + 10 + 2 * i, (int16_t)(a[2 * i] | (a[2 * i + 1] << 8)));
  put16(p + 16, (int16_t)((g[0] << 8) | g[1]));
  sendFrame(MSG_IMU, p, IMU_PAYLOAD);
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

void setup() {
  pinMode(PIN_LEFT_PWM, OUTPUT); pinMode(PIN_LEFT_DIR, OUTPUT);
  pinMode(PIN_RIGHT_PWM, OUTPUT); pinMode(PIN_RIGHT_DIR, OUTPUT);
  for (uint8_t v = 0; v < VALVES; v++) {
    pinMode(PIN_FIRST_VALVE + v, OUTPUT);
    digitalWrite(PIN_FIRST_VALVE + v, LOW);
    valveOpen[v] = false;
    valveCloseMs[v] = 0;
  }
  applyDrive(0, 0);
  Serial.begin(HOST_BAUD);
  Serial1.begin(GPS_BAUD);
  Wire.begin();
  Wire.setClock(400000UL);                       // both chips support fast-mode I2C
  imuOk = setupImu();
  nextImuUs = micros();
}

void loop() {
  unsigned long nowUs = micros(), now = millis();
  if ((long)(nowUs - nextImuUs) >= 0) {
    nextImuUs += IMU_PERIOD_US;
    if (imuOk) sendImu(nowUs);
  }
  while (Serial.available()) receive(Serial.read());
  pollGps();
  if (!watchdogStopped && now - lastDriveMs > WATCHDOG_MS) {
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
}
