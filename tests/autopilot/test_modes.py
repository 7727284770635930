from common.modes import Mode, mode_from_custom, mode_from_label, mode_from_px4


def test_custom_mode_words_are_px4s():
    assert Mode.POSCTL.custom_mode == 0x00030000
    assert Mode.OFFBOARD.custom_mode == 0x00060000
    assert Mode.TAKEOFF.custom_mode == 0x02040000
    assert Mode.LOITER.custom_mode == 0x03040000
    assert Mode.MISSION.custom_mode == 0x04040000
    assert Mode.RTL.custom_mode == 0x05040000
    assert Mode.LAND.custom_mode == 0x06040000


def test_round_trips_and_labels():
    for mode in Mode:
        assert mode_from_custom(mode.custom_mode) is mode
        assert mode_from_label(mode.label) is mode
        assert mode_from_px4(*mode.value) is mode
    assert Mode.LAND.label == "AUTO.LAND" and Mode.OFFBOARD.label == "OFFBOARD"
    assert mode_from_label("land") is Mode.LAND


def test_unknown_modes():
    assert mode_from_px4(4, 0) is None  # AUTO without a known sub mode
    assert mode_from_px4(1, 0) is None  # MANUAL is not offered
    assert mode_from_label("ACRO") is None
