"""The tick schedule the runner and the gym env share. No PyBullet."""

from agritwin.runner.schedule import TickSchedule


def test_ticks_fire_at_their_rates_on_a_240_hz_physics_clock_camera_first():
    s = TickSchedule.from_rates(camera_fps=10.0, control_rate_hz=20.0)
    cams, ctls, t, step = [], [], 0.0, 0
    while not s.ended(t, 1.0):
        if s.camera_due(t):
            cams.append(step)
        if s.control_due(t):
            ctls.append(step)
        step += 1
        t += 1.0 / 240.0  # accumulated as the world's time is: the slack absorbs the rounding
    assert cams == list(range(0, 240, 24))
    assert ctls == list(range(0, 240, 12))


def test_control_takes_next_frame_when_it_comes_before_the_next_camera_tick():
    s = TickSchedule.from_rates(camera_fps=10.0, control_rate_hz=20.0)
    assert s.camera_due(0.0)
    assert s.control_takes_next_frame()  # control at 0 s, next frame at 0.1 s
    assert s.control_due(0.0)
    assert s.control_takes_next_frame()  # control at 0.05 s < 0.1 s
    assert s.control_due(0.05) and not s.control_takes_next_frame()  # next control 0.1 s = next frame
