import pytest

from agritwin.errors import ProtocolError
from agritwin.hal.nmea import Gga, Ignored, Rmc, Vtg, checksum, encode, format_lat, format_lon, parse_sentence
from agritwin.hal.nmea_stream import NmeaStream

# Published examples (gpsd / NMEA references), checksums as printed there.
GGA = "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47"
RMC = "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A"
VTG = "$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48"


def test_published_sentences_decode():
    g = parse_sentence(GGA)
    assert isinstance(g, Gga) and g.utc_time_s == 12 * 3600 + 35 * 60 + 19
    assert g.lat_deg == pytest.approx(48 + 7.038 / 60) and g.lon_deg == pytest.approx(11 + 31 / 60)
    assert (g.fix_quality, g.satellites, g.hdop, g.altitude_m) == (1, 8, 0.9, 545.4)
    r = parse_sentence(RMC)
    assert isinstance(r, Rmc) and r.valid and r.utc_date == "1994-03-23"
    assert r.speed_mps == pytest.approx(22.4 * 1852 / 3600) and r.course_deg == 84.4
    v = parse_sentence(VTG)
    assert isinstance(v, Vtg) and v.course_deg == 54.7 and v.speed_mps == pytest.approx(10.2 / 3.6)


@pytest.mark.parametrize("talker", ["GP", "GN", "GL", "GA", "GB"])
def test_any_talker_and_southern_western_hemispheres(talker):
    g = parse_sentence(encode(f"{talker}GGA,000001.50,3351.1234,S,07038.5000,W,2,12,0.7,5.0,M,,M,,").decode().strip())
    assert g.talker == talker and g.lat_deg < 0 and g.lon_deg == pytest.approx(-(70 + 38.5 / 60))
    assert g.utc_time_s == 1.5


@pytest.mark.parametrize("line, reason", [
    (GGA[:-1] + "8", "checksum"),
    (GGA[:40], "truncated"),
    (GGA.split("*")[0], "truncated"),
    ("$GPGGA," + "1" * 80 + "*00", "overlong"),
    ("GPGGA,1*00", "no start"),
    (encode("GPGGA,12x519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,,M,,").decode().strip(), "bad field"),
])
def test_bad_lines_are_rejected_with_a_reason(line, reason):
    with pytest.raises(ProtocolError, match=reason):
        parse_sentence(line)


def test_empty_fields_no_fix_and_proprietary():
    g = parse_sentence(encode("GPGGA,,,,,,0,,,,,,,,").decode().strip())
    assert g.fix_quality == 0 and g.lat_deg is None and g.utc_time_s is None and g.satellites is None
    assert parse_sentence(encode("PUBX,00,081350.00").decode().strip()) == Ignored("proprietary")
    assert parse_sentence(encode("GPGSV,3,1,11,03,03,111,00").decode().strip()) == Ignored("GSV")


def test_lowercase_checksum_is_accepted():
    body = GGA[1:].split("*")[0]
    assert isinstance(parse_sentence(f"${body}*{checksum(body):02x}"), Gga)


def test_stream_splits_across_reads_and_counts_everything():
    s = NmeaStream()
    data = (RMC + "\r\n" + GGA + "\r\n").encode()
    fixes = []
    for i in range(0, len(data), 7):                  # arrives in 7-byte pieces
        fixes += s.feed(data[i:i + 7], stamp_s=0.0)
    assert len(fixes) == 1 and fixes[0].speed_mps == pytest.approx(22.4 * 1852 / 3600)
    assert fixes[0].utc_date == "1994-03-23"
    fixes = s.feed(b"\xff\xfe" + b"$" + b"A" * 200 + b"\r\n" + encode("GPGGA,123520,,,,,0,00,,,M,,M,,"), stamp_s=1.0)
    assert fixes == [] and s.stats.rejected == 1 and s.stats.reasons["overlong"] == 1
    assert s.stats.noise_bytes >= 2 and s.stats.no_fix == 1 and s.stats.good == 3


def test_coordinate_formatting_rounds_into_the_next_degree():
    assert format_lat(47.99999999999) == ("4800.000000", "N")
    assert format_lon(-8.5) == ("00830.000000", "W")
