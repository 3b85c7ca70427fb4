"""MIT frame codec: firmware conversions, field layout, special-frame safety."""
import pytest

from ascento_can.mit import (
    ENTER_MOTOR_MODE, EXIT_MOTOR_MODE, MOTOR_MODELS, SET_ZERO, MitCommand, MitReply, decode_command,
    decode_reply, encode_command, encode_reply, float_to_uint, lsb, uint_to_float,
)

AK10 = MOTOR_MODELS["AK10-9"]


def test_firmware_conversion_truncates_and_midscale_is_not_zero():
    assert float_to_uint(0.0, -50.0, 50.0, 12) == 2047
    # v = 0 decodes to about -0.012 rad/s on +-50 rad/s (shared/notes/CAN_MIT_PROTOCOL.md)
    assert uint_to_float(2047, -50.0, 50.0, 12) == pytest.approx(-0.0122, abs=1e-4)
    assert float_to_uint(99.0, -50.0, 50.0, 12) == 4095  # clamped
    assert float_to_uint(-99.0, -50.0, 50.0, 12) == 0


def test_command_layout_big_endian_nibbles():
    data = encode_command(MitCommand(12.5, -50.0, 0.0, 5.0, 0.0), AK10)
    # p at max -> clamped to 2**16 - 2 so that it never forms a special frame
    assert data[0:2] == bytes([0xFF, 0xFE])
    assert data[2] == 0x00 and data[3] >> 4 == 0x0  # v = min
    assert (data[3] & 0xF) == 0 and data[4] == 0  # kp = 0
    assert data[5] == 0xFF and data[6] >> 4 == 0xE  # kd max clamped to 4094 = 0xFFE
    t = ((data[6] & 0xF) << 8) | data[7]
    assert t == float_to_uint(0.0, -65.0, 65.0, 12)


def test_round_trip_within_one_lsb():
    command = MitCommand(1.234, -3.21, 40.0, 1.0, 2.5)
    back = decode_command(encode_command(command, AK10), AK10)
    assert back.position_rad == pytest.approx(command.position_rad, abs=lsb(-12.5, 12.5, 16))
    assert back.velocity_rad_s == pytest.approx(command.velocity_rad_s, abs=lsb(-50, 50, 12))
    assert back.kp == pytest.approx(40.0, abs=lsb(0, 500, 12))
    assert back.kd == pytest.approx(1.0, abs=lsb(0, 5, 12))
    assert back.torque_nm == pytest.approx(2.5, abs=lsb(-65, 65, 12))


def test_no_command_can_equal_a_special_frame():
    extreme = MitCommand(1e9, 1e9, 1e9, 1e9, 1e9)
    data = encode_command(extreme, AK10)
    assert data not in (ENTER_MOTOR_MODE, EXIT_MOTOR_MODE, SET_ZERO)
    assert data == bytes([0xFF, 0xFE, 0xFF, 0xEF, 0xFE, 0xFF, 0xEF, 0xFE])


@pytest.mark.parametrize("length", [6, 8])
def test_reply_round_trip(length):
    reply = MitReply(3, -2.0, 7.5, -4.0, 41, 1)
    back = decode_reply(encode_reply(reply, AK10, length), AK10)
    assert back.motor_id == 3
    assert back.position_rad == pytest.approx(-2.0, abs=lsb(-12.5, 12.5, 16))
    assert back.velocity_rad_s == pytest.approx(7.5, abs=lsb(-50, 50, 12))
    assert back.torque_nm == pytest.approx(-4.0, abs=lsb(-65, 65, 12))
    if length == 8:
        assert (back.temperature_c, back.error) == (41, "over_temperature")
    else:
        assert back.temperature_c is None and back.error is None


def test_bad_lengths_raise():
    with pytest.raises(ValueError, match="8 bytes"):
        decode_command(b"\x00" * 6, AK10)
    with pytest.raises(ValueError, match="6 or 8 bytes"):
        decode_reply(b"\x00" * 3, AK10)
