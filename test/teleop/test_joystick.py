"""Joystick readers fed the Linux js and evdev byte formats through pipes."""
import os

import pytest

from ascento_teleop.joystick import (
    ABS_RX, ABS_X, ABS_Y, BTN_EAST, BTN_SOUTH, EV_ABS, EV_KEY, EV_SYN, JS_EVENT_AXIS,
    JS_EVENT_BUTTON, JS_EVENT_INIT, AbsAxis, EvdevReader, JsReader, input_event_bytes,
    js_event_bytes,
)


@pytest.fixture
def pipe():
    read_fd, write_fd = os.pipe()
    yield read_fd, write_fd
    for fd in (read_fd, write_fd):
        try:
            os.close(fd)
        except OSError:
            pass


def test_js_axes_buttons_and_init_burst(pipe):
    read_fd, write_fd = pipe
    reader = JsReader(read_fd, num_axes=4, num_buttons=3)
    os.write(write_fd, js_event_bytes(JS_EVENT_AXIS | JS_EVENT_INIT, 0, 0)
             + js_event_bytes(JS_EVENT_BUTTON | JS_EVENT_INIT, 2, 0)
             + js_event_bytes(JS_EVENT_AXIS, 1, -32767)
             + js_event_bytes(JS_EVENT_AXIS, 3, 16384)
             + js_event_bytes(JS_EVENT_BUTTON, 2, 1))
    state = reader.poll(now_s=1.0)
    assert state.connected and state.events == 5
    assert state.axes == pytest.approx([0.0, -1.0, 0.0, 16384 / 32767])
    assert state.buttons == [False, False, True]
    assert state.last_event_time_s == 1.0


def test_js_partial_records_are_kept_for_the_next_poll(pipe):
    read_fd, write_fd = pipe
    reader = JsReader(read_fd, 2, 2)
    record = js_event_bytes(JS_EVENT_BUTTON, 1, 1)
    os.write(write_fd, record[:5])
    assert reader.poll(0.0).events == 0
    os.write(write_fd, record[5:])
    state = reader.poll(0.1)
    assert state.events == 1 and state.buttons == [False, True]


def test_js_unknown_indices_are_counted_not_applied(pipe):
    read_fd, write_fd = pipe
    reader = JsReader(read_fd, 2, 2)
    os.write(write_fd, js_event_bytes(JS_EVENT_AXIS, 7, 1000) + js_event_bytes(JS_EVENT_BUTTON, 9, 1)
             + js_event_bytes(0x04, 0, 0))
    state = reader.poll(0.0)
    assert state.events == 0
    assert state.counters["unknown_axis"] == 1
    assert state.counters["unknown_button"] == 1
    assert state.counters["unknown_event_type"] == 1


def test_js_device_loss_is_reported_not_raised(pipe):
    read_fd, write_fd = pipe
    reader = JsReader(read_fd, 2, 2)
    assert reader.poll(0.0).connected
    os.close(write_fd)
    assert reader.poll(0.1).connected is False
    assert reader.poll(0.2).connected is False


def test_evdev_axes_normalised_by_range_and_keys(pipe):
    read_fd, write_fd = pipe
    reader = EvdevReader(read_fd, [AbsAxis(ABS_X, -32768, 32767), AbsAxis(ABS_Y, 0, 255),
                                   AbsAxis(ABS_RX, -32768, 32767)], [BTN_SOUTH, BTN_EAST])
    os.write(write_fd, input_event_bytes(EV_ABS, ABS_X, 32767) + input_event_bytes(EV_ABS, ABS_Y, 0)
             + input_event_bytes(EV_KEY, BTN_EAST, 1) + input_event_bytes(EV_SYN, 0, 0)
             + input_event_bytes(EV_KEY, BTN_SOUTH, 2) + input_event_bytes(EV_ABS, 0x28, 5))
    state = reader.poll(0.0)
    assert state.axes == pytest.approx([1.0, -1.0, 0.0])
    assert state.buttons == [True, True]  # value 2 = autorepeat still means held
    assert state.events == 4 and state.counters["unknown_axis"] == 1
    os.write(write_fd, input_event_bytes(EV_KEY, BTN_EAST, 0))
    assert reader.poll(0.1).buttons == [True, False]
