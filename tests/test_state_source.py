"""DebouncedState: readings-debounce for every change, and fall_hold_s for a true atom's fall."""

from pacts_core.planning.state_source import DebouncedState

ATOMS = ["(a)", "(b)"]


def tracker(fall_hold_s=0.0):
    return DebouncedState(atoms=ATOMS, initial={"(a)"}, threshold=0.5, debounce=2,
                          fall_hold_s=fall_hold_s)


def test_without_a_fall_hold_two_readings_drop_an_atom():
    state = tracker()
    assert state.update({"(a)": 0.1}, "s", now=0.0) == []
    assert state.update({"(a)": 0.1}, "s", now=0.2) == [("(a)", False)]


def test_a_fall_must_span_the_hold_however_many_readings_show_it():
    state = tracker(fall_hold_s=0.6)
    for now in (0.0, 0.2, 0.4):  # three readings, 0.4 s: a flicker, kept true
        assert state.update({"(a)": 0.1}, "s", now=now) == []
    assert state.update({"(a)": 0.1}, "s", now=0.6) == [("(a)", False)]
    assert state.state == frozenset()


def test_a_true_reading_restarts_the_hold_and_rises_keep_the_readings_debounce():
    state = tracker(fall_hold_s=0.6)
    state.update({"(a)": 0.1}, "s", now=0.0)
    state.update({"(a)": 0.1}, "s", now=0.4)
    state.update({"(a)": 0.9}, "s", now=0.5)  # back: the fall starts over
    assert state.update({"(a)": 0.1}, "s", now=0.8) == []
    assert state.update({"(a)": 0.1}, "s", now=1.2) == []
    assert state.update({"(a)": 0.1}, "s", now=1.5) == [("(a)", False)]
    state.update({"(b)": 0.9}, "s", now=2.0)  # a rise: two readings, no hold
    assert state.update({"(b)": 0.9}, "s", now=2.01) == [("(b)", True)]


def test_two_slow_readings_span_the_hold_at_once():
    """A transit skill reads once per 8-step chunk (0.8 s at 10 Hz): its two readings already
    span 0.6 s, so a real closing is dropped as soon as without the hold."""
    state = tracker(fall_hold_s=0.6)
    state.update({"(a)": 0.0}, "s", now=0.0)
    assert state.update({"(a)": 0.0}, "s", now=0.8) == [("(a)", False)]
