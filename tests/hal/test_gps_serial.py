import time

from agritwin.hal.gps_serial import NmeaGps
from agritwin.hal.nmea import encode, format_lat, format_lon, format_time

from .ptys import PtyDevice, run_until, start_thread

JOIN_S = 5.0


def gga(t_s: float, lat: float = 47.3977, lon: float = 8.5456, talker: str = "GP") -> bytes:
    la, ns = format_lat(lat)
    lo, ew = format_lon(lon)
    return encode(f"{talker}GGA,{format_time(t_s)},{la},{ns},{lo},{ew},1,09,0.9,410.2,M,47.0,M,,")


def corrupt(sentence: bytes) -> bytes:
    body = bytearray(sentence)
    body[10] ^= 0x01  # one flipped bit: the checksum no longer matches
    return bytes(body)


def test_driver_keeps_every_good_sentence_through_junk_and_a_replug():
    dev = PtyDevice()
    gps = NmeaGps(dev.port(), clock=time.monotonic)
    fixes = []

    def device():
        dev.write(gga(1.0, talker="GN") + corrupt(gga(1.5)) + b"\x00\xff\x13noise" + gga(2.0, talker="GL"))
        dev.write(gga(2.5)[:30] + gga(3.0, talker="GA"))          # cut short, then a good one on the same line
        dev.write(b"$GPGGA," + b"9" * 100 + b"\r\n" + gga(3.5, talker="GB"))   # overlong junk
        dev.write(encode("PGRME,15.0,M,45.0,M,25.0,M") + encode("GPGGA,120004.00,,,,,0,00,99.99,,,,,,"))
        time.sleep(0.3)
        dev.unplug()
        time.sleep(0.3)
        dev.plug()
        time.sleep(0.3)  # the driver retries every ≤ 0.1 s: it is back before the next sentences
        dev.write(gga(5.0) + gga(5.5))

    worker = start_thread(device)
    ok = run_until(lambda: fixes.extend(gps.read()), lambda: len(fixes) >= 6 and not worker.is_alive(), timeout_s=JOIN_S)
    worker.join(JOIN_S)
    assert not worker.is_alive()
    assert ok, f"got {[f.utc_time_s for f in fixes]}"
    times = [f.utc_time_s for f in fixes]
    assert times == [1.0, 2.0, 3.0, 3.5, 5.0, 5.5]
    assert [f.talker for f in fixes[:4]] == ["GN", "GL", "GA", "GB"]
    stats = gps.stats
    assert stats.reasons["checksum"] == 1 and stats.reasons["truncated"] == 1 and stats.reasons["overlong"] == 1
    assert stats.rejected == 3 and stats.ignored == 1 and stats.no_fix == 1
    assert stats.noise_bytes >= 8
    assert gps.port.disconnects >= 1 and gps.port.reconnects >= 1
    gps.close()
    dev.close()
