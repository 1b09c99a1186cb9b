"""Drivers that believe a checksum but not an impossible value (issue 19): NMEA fields in range, counted as
rejected; a repeated board frame counted as a duplicate; `hal --json` never prints NaN or Infinity."""

import io
import json

import pytest

from agritwin.cli import main
from agritwin.errors import ProtocolError
from agritwin.hal.nmea import encode, parse_sentence
from agritwin.hal.protocol import IMU_STRUCT, FrameDecoder, MsgType, encode_frame

GOOD_GGA = "GPGGA,120001.00,4723.862,N,00832.736,E,1,08,0.9,410.0,M,47.0,M,,"
GOOD_RMC = "GPRMC,120001.00,A,4723.862,N,00832.736,E,0.5,90.0,280224,,,A"


def line(body: str) -> str:
    return encode(body).decode().rstrip("\r\n")


def test_good_sentences_still_parse():
    gga = parse_sentence(line(GOOD_GGA))
    assert abs(gga.lat_deg - 47.3977) < 1e-6 and gga.satellites == 8 and gga.altitude_m == 410.0
    assert parse_sentence(line(GOOD_RMC)).utc_date == "2024-02-28"
    assert parse_sentence(line(GOOD_RMC.replace("280224", "290224"))).utc_date == "2024-02-29"  # a leap year


@pytest.mark.parametrize("old, new, kind", [
    ("4723.862,N", "9958.800,N", GOOD_GGA),      # latitude 99.98°
    ("00832.736,E", "18039.000,E", GOOD_GGA),    # longitude 180.65°
    ("00832.736,E", "99939.000,E", GOOD_GGA),    # 999.65°
    ("4723.862", "4761.000", GOOD_GGA),          # 61 minutes
    ("4723.862", "48-7.038", GOOD_GGA),
    ("4723.862", "47nan", GOOD_GGA),
    (",08,", ",-5,", GOOD_GGA),                  # -5 satellites
    (",0.9,", ",nan,", GOOD_GGA),                # hdop NaN
    (",410.0,", ",inf,", GOOD_GGA),              # altitude infinite
    (",410.0,", ",1e300,", GOOD_GGA),
    (",1,08,", ",9,08,", GOOD_GGA),              # fix quality 9
    ("120001.00", "126101.00", GOOD_GGA),        # minute 61
    ("120001.00", "1200nan", GOOD_GGA),
    ("280224", "310224", GOOD_RMC),              # 31 February
    ("280224", "281324", GOOD_RMC),              # month 13
    ("280224", "290223", GOOD_RMC),              # 29 February 2023
    (",0.5,90.0,", ",inf,90.0,", GOOD_RMC),
    (",0.5,90.0,", ",-3,90.0,", GOOD_RMC),
    (",0.5,90.0,", ",0.5,400.0,", GOOD_RMC),     # course 400°
])
def test_impossible_values_are_rejected(old, new, kind):
    body = kind.replace(old, new)
    assert body != kind
    with pytest.raises(ProtocolError, match="^(implausible|bad field)$"):
        parse_sentence(line(body))


def test_hal_gps_counts_implausible_sentences_and_prints_no_fix(monkeypatch, capsys):
    data = b"".join(encode(GOOD_GGA.replace(a, b)) for a, b in
                    [("4723.862,N", "9958.800,N"), (",08,", ",-5,"), (",0.9,", ",nan,"), (",410.0,", ",inf,")])
    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(data + encode(GOOD_GGA))))
    assert main(["hal", "gps", "--port", "-", "--json"]) == 0
    out, err = capsys.readouterr()
    fixes = [json.loads(x) for x in out.splitlines()]  # strict JSON: NaN would not parse back as a number
    assert len(fixes) == 1 and fixes[0]["satellites"] == 8
    assert "NaN" not in out and "Infinity" not in out
    assert "4 rejected sentences (implausible 4)" in err


def imu_frame(seq, t_us):
    return encode_frame(MsgType.IMU, seq, IMU_STRUCT.pack(t_us, 1, 2, 3, 4, 5, 6, 7))


def test_a_repeated_frame_is_a_duplicate_not_255_lost():
    dec = FrameDecoder()
    frames = dec.feed(imu_frame(0, 0) + imu_frame(1, 10_000) + imu_frame(1, 10_000) + imu_frame(2, 20_000))
    assert [f.seq for f in frames] == [0, 1, 2]
    assert dec.stats.duplicates == 1 and dec.stats.lost == 0
    dec.feed(imu_frame(4, 40_000))
    assert dec.stats.lost == 1  # a real gap is still a gap


def test_hal_imu_prints_a_repeated_frame_once(monkeypatch, capsys):
    data = imu_frame(0, 0) + imu_frame(1, 10_000) + imu_frame(1, 10_000) + imu_frame(2, 20_000)
    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(data)))
    assert main(["hal", "imu", "--port", "-", "--json"]) == 0
    out, err = capsys.readouterr()
    assert [json.loads(x)["seq"] for x in out.splitlines()] == [0, 1, 2]
    assert "0 lost by sequence, 1 duplicates" in err


def test_json_line_turns_non_finite_numbers_into_null():
    from agritwin.commands.hal import json_line

    assert json.loads(json_line({"a": float("nan"), "b": [1.0, float("inf")], "c": {"d": -float("inf")}})) == \
        {"a": None, "b": [1.0, None], "c": {"d": None}}
