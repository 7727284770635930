"""A command's ACK bookkeeping: retries with rising confirmation, IN_PROGRESS, other commands' ACKs."""

from pymavlink.dialects.v20 import common as mavlink

from gcs.commands import PendingCommand, command_name, result_name

ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM


def test_retries_raise_the_confirmation_then_expire():
    p = PendingCommand(ARM, now=0.0, timeout_s=1.0, retries=2)
    assert p.confirmation == 0 and not p.resend_due(0.5)
    assert p.resend_due(1.0)
    p.resent(1.0)
    assert p.confirmation == 1
    p.resent(2.0)
    assert p.confirmation == 2 and not p.expired(2.5)
    assert not p.resend_due(3.0) and p.expired(3.0)


def test_only_this_commands_final_ack_ends_the_wait():
    p = PendingCommand(ARM, now=0.0, timeout_s=1.0)
    assert not p.on_ack(mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_RESULT_ACCEPTED, 0, 0.1)
    assert not p.on_ack(ARM, mavlink.MAV_RESULT_IN_PROGRESS, 40, 0.9)
    assert not p.resend_due(1.5)  # IN_PROGRESS restarted the wait
    assert p.on_ack(ARM, mavlink.MAV_RESULT_DENIED, 0, 1.6)
    assert p.result == mavlink.MAV_RESULT_DENIED


def test_names():
    assert result_name(mavlink.MAV_RESULT_TEMPORARILY_REJECTED) == "TEMPORARILY_REJECTED"
    assert command_name(ARM) == "COMPONENT_ARM_DISARM"
