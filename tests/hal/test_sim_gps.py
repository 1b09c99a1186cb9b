import numpy as np

from agritwin.model.geodesy import GeoOrigin, geodetic_to_enu
from agritwin.hal.nmea_stream import NmeaStream
from agritwin.hal.samples import TruthState
from agritwin.hal.sim_gps import SimGps, SimGpsParams

ORIGIN = GeoOrigin(47.3977, 8.5456, 410.0)


def run(params: SimGpsParams, truth, seconds: float, seed: int = 0):
    gps = SimGps(params, origin=ORIGIN, rng=np.random.default_rng(seed))
    stream = NmeaStream()
    fixes = []
    for k in range(int(seconds * 50)):
        fixes += stream.feed(gps.feed(truth(k / 50)), stamp_s=k / 50)
    return fixes, stream


def test_noise_rate_and_course_of_a_moving_receiver():
    v = 0.5
    truth = lambda t: TruthState(stamp_s=t, x_m=100.0 + v * t, y_m=-40.0, yaw_rad=0.0, speed_mps=v)
    params = SimGpsParams(rate_hz=5.0, horizontal_noise_m=0.5, talker="GN")
    fixes, stream = run(params, truth, 200.0)
    assert len(fixes) == 1000 and stream.stats.rejected == 0
    e, n, _ = geodetic_to_enu(np.array([f.lat_deg for f in fixes]), np.array([f.lon_deg for f in fixes]),
                              ORIGIN.alt_m, origin=ORIGIN)
    t = np.array([f.utc_time_s for f in fixes]) - params.start_utc_s
    de, dn = e - (100.0 + v * t), n + 40.0
    assert abs(de.std() - 0.5) < 0.05 and abs(dn.std() - 0.5) < 0.05 and abs(de.mean()) < 0.05
    assert all(f.course_deg == 90.0 and f.talker == "GN" for f in fixes)
    assert abs(np.mean([f.speed_mps for f in fixes]) - v) < 0.01
    assert np.allclose(np.diff(t), 0.2)


def test_outage_gives_no_fix_sentences_and_then_fixes_again():
    truth = lambda t: TruthState(stamp_s=t, x_m=0.0, y_m=0.0, yaw_rad=0.0)
    fixes, stream = run(SimGpsParams(rate_hz=5.0, outages_s=((2.0, 4.0),), fix_quality=4), truth, 6.0)
    t = np.array([f.utc_time_s for f in fixes]) - SimGpsParams().start_utc_s
    assert not np.any((t >= 2.0) & (t < 4.0)) and t.max() > 5.5
    assert stream.stats.no_fix == 2 * 10        # GGA quality 0 and RMC status V for each of the 10 epochs
    assert all(f.fix_quality == 4 for f in fixes)
