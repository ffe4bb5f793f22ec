"""Fixtures of the segment's tests: each module sets its own ``clock``."""

from __future__ import annotations

import pytest

from contract.ethercat import AlState
from hil.ethercat_frames import set_state
from tests.drive_emulator.ethercat.master import (
    assign_stations,
    make_segment,
    program_mailboxes,
)


@pytest.fixture
def segment(clock):
    """Six drives on a segment, station addresses assigned as config_init does."""
    segment = make_segment(clock)
    assign_stations(segment)
    return segment


@pytest.fixture
def pre_op(segment):
    """The segment with its mailboxes programmed, every slave in PRE-OP."""
    program_mailboxes(segment)
    set_state(segment, AlState.PRE_OP)
    assert all(d.application_layer.state is AlState.PRE_OP for d in segment.drives)
    return segment
