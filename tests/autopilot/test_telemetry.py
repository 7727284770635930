from autopilot.telemetry import TelemetryScheduler


def count(sched, t0, t1, dt=0.001):
    n = {}
    for k in range(round((t1 - t0) / dt)):
        for i in sched.due(t0 + k * dt):
            n[i] = n.get(i, 0) + 1
    return n


def test_default_rates_on_the_given_clock():
    s = TelemetryScheduler({0: 1.0, 30: 20.0, 148: 0.0})
    n = count(s, 0.0, 10.0)
    assert n[0] == 10 and n[30] == 200 and 148 not in n


def test_set_interval_off_default_and_refusal():
    s = TelemetryScheduler({0: 1.0, 30: 20.0}, streamable=frozenset({0, 30, 32}))
    assert s.set_interval(30, 200_000, 0.0)  # 5 Hz
    assert s.interval_us(30) == 200_000
    assert count(s, 0.0, 10.0)[30] == 50
    assert s.set_interval(32, 10_000, 10.0)  # not streamed by default, can be
    assert s.set_interval(0, -1, 10.0)  # off
    n = count(s, 10.0, 11.0)
    assert 0 not in n and n[32] == 100 and s.interval_us(0) == -1
    assert s.set_interval(0, 0, 11.0)  # back to the default rate
    assert count(s, 11.0, 16.0)[0] == 5
    assert not s.set_interval(999, 1000, 0.0)
    assert not s.set_interval(30, float("nan"), 0.0)


def test_sys_status_reports_the_geofence_enabled_and_healthy_until_breached():
    from pymavlink.dialects.v20 import common as M

    from autopilot.telemetry_messages import sys_status

    fence = M.MAV_SYS_STATUS_GEOFENCE
    ok = sys_status(True, True, True, True)
    assert ok.onboard_control_sensors_present & fence and ok.onboard_control_sensors_enabled & fence
    assert ok.onboard_control_sensors_health & fence
    assert not sys_status(True, True, True, False).onboard_control_sensors_health & fence
    assert not sys_status(True, True, False, True).onboard_control_sensors_enabled & fence
