"""The slave's EtherCAT AL state machine against ETG.1000.6, written out independently."""

from __future__ import annotations

import itertools

import pytest

from contract.ethercat import AlState
from drive_emulator.application_layer import ApplicationLayer

INIT, PRE_OP, BOOT, SAFE_OP, OP = (
    AlState.INIT,
    AlState.PRE_OP,
    AlState.BOOT,
    AlState.SAFE_OP,
    AlState.OP,
)

# The ESM's allowed state changes, transcribed from the standard.
STANDARD_ALLOWED = {
    (INIT, PRE_OP),
    (INIT, BOOT),
    (PRE_OP, SAFE_OP),
    (PRE_OP, INIT),
    (SAFE_OP, OP),
    (SAFE_OP, PRE_OP),
    (SAFE_OP, INIT),
    (OP, SAFE_OP),
    (OP, PRE_OP),
    (OP, INIT),
    (BOOT, INIT),
}
STANDARD_REFUSED = {
    (source, target)
    for source, target in itertools.product(AlState, AlState)
    if source != target and (source, target) not in STANDARD_ALLOWED
}

INVALID_STATE_CHANGE = 0x0011
UNKNOWN_STATE = 0x0012
NO_VALID_OUTPUTS = 0x0019
SYNC_MANAGER_WATCHDOG = 0x001B


def layer_in(state: AlState) -> ApplicationLayer:
    """A slave brought to ``state`` by allowed requests, with valid outputs, no error."""
    layer = ApplicationLayer()
    layer.outputs_valid = True
    path = {
        INIT: [],
        PRE_OP: [PRE_OP],
        SAFE_OP: [PRE_OP, SAFE_OP],
        OP: [PRE_OP, SAFE_OP, OP],
        BOOT: [BOOT],
    }[state]
    for step in path:
        assert layer.request(step)
    assert layer.state is state
    assert not layer.error
    return layer


def test_starts_in_init_without_error() -> None:
    layer = ApplicationLayer()
    assert layer.state is INIT
    assert not layer.error
    assert layer.status_code == 0
    assert layer.al_status_register == 0x01
    assert not layer.outputs_valid


def test_refused_set_is_the_complement() -> None:
    assert len(STANDARD_REFUSED) == 5 * 4 - len(STANDARD_ALLOWED)


@pytest.mark.parametrize(("source", "target"), sorted(STANDARD_ALLOWED))
def test_allowed_transitions(source: AlState, target: AlState) -> None:
    layer = layer_in(source)
    assert layer.request(target)
    assert layer.state is target
    assert not layer.error
    assert layer.status_code == 0
    assert layer.al_status_register == int(target)


@pytest.mark.parametrize(("source", "target"), sorted(STANDARD_REFUSED))
def test_refused_transitions(source: AlState, target: AlState) -> None:
    layer = layer_in(source)
    assert not layer.request(target)
    assert layer.state is source
    assert layer.error
    assert layer.status_code == INVALID_STATE_CHANGE
    assert layer.al_status_register == int(source) | 0x10


@pytest.mark.parametrize("state", list(AlState))
def test_requesting_the_current_state_is_a_no_op(state: AlState) -> None:
    layer = layer_in(state)
    assert layer.request(state)
    assert layer.state is state
    assert not layer.error


@pytest.mark.parametrize("requested", [0, 5, 6, 7, 9, 15])
def test_unknown_requested_state(requested: int) -> None:
    layer = layer_in(PRE_OP)
    assert not layer.request(requested)
    assert layer.state is PRE_OP
    assert layer.error
    assert layer.status_code == UNKNOWN_STATE


def test_op_needs_valid_outputs() -> None:
    layer = layer_in(SAFE_OP)
    layer.outputs_valid = False
    assert not layer.request(OP)
    assert layer.state is SAFE_OP
    assert layer.error
    assert layer.status_code == NO_VALID_OUTPUTS
    layer.outputs_valid = True
    assert not layer.request(OP)  # not acknowledged yet
    assert layer.request(OP, acknowledge_error=True)
    assert layer.state is OP
    assert not layer.error
    assert layer.status_code == 0


def test_error_blocks_higher_states_until_acknowledged() -> None:
    layer = layer_in(PRE_OP)
    assert not layer.request(OP)  # PRE-OP -> OP is no allowed change
    assert layer.status_code == INVALID_STATE_CHANGE
    assert not layer.request(SAFE_OP)
    assert layer.state is PRE_OP
    assert layer.status_code == INVALID_STATE_CHANGE  # the ignored request adds no error
    assert layer.error
    assert layer.request(PRE_OP)  # the same state is fine, the flag stays
    assert layer.error
    assert layer.request(SAFE_OP, acknowledge_error=True)
    assert layer.state is SAFE_OP
    assert not layer.error


def test_lower_states_are_served_while_the_error_flag_is_set() -> None:
    layer = layer_in(OP)
    layer.watchdog_expired()
    assert layer.request(PRE_OP)
    assert layer.state is PRE_OP
    assert layer.error  # still to be acknowledged
    assert layer.request(INIT)
    assert layer.state is INIT
    assert layer.status_code == SYNC_MANAGER_WATCHDOG


def test_acknowledge_alone_clears_the_error() -> None:
    layer = layer_in(SAFE_OP)
    layer.request(BOOT)
    assert layer.error
    assert layer.request(SAFE_OP, acknowledge_error=True)
    assert not layer.error
    assert layer.status_code == 0
    assert layer.al_status_register == int(SAFE_OP)


def test_watchdog_drops_op_to_safe_op_with_error() -> None:
    layer = layer_in(OP)
    layer.watchdog_expired()
    assert layer.state is SAFE_OP
    assert layer.error
    assert layer.status_code == SYNC_MANAGER_WATCHDOG
    assert layer.al_status_register == 0x14
    assert not layer.outputs_valid
    assert not layer.processes_outputs
    assert layer.sends_inputs
    # Back to OP: acknowledge, and a valid frame first.
    assert not layer.request(OP, acknowledge_error=True)
    assert layer.status_code == NO_VALID_OUTPUTS
    layer.outputs_valid = True
    assert layer.request(OP, acknowledge_error=True)
    assert layer.state is OP


@pytest.mark.parametrize("state", [INIT, PRE_OP, SAFE_OP, BOOT])
def test_watchdog_outside_op_changes_no_state(state: AlState) -> None:
    layer = layer_in(state)
    layer.watchdog_expired()
    assert layer.state is state
    assert not layer.error
    assert not layer.outputs_valid


# state: (processes_outputs, sends_inputs, mailbox_available, sdo_available, wkc increment)
EXPECTED_PROPERTIES = {
    INIT: (False, False, False, False, 0),
    PRE_OP: (False, False, True, True, 0),
    BOOT: (False, False, True, False, 0),
    SAFE_OP: (False, True, True, True, 3),
    OP: (True, True, True, True, 3),
}


@pytest.mark.parametrize("state", list(AlState))
def test_properties_per_state(state: AlState) -> None:
    layer = layer_in(state)
    assert (
        layer.processes_outputs,
        layer.sends_inputs,
        layer.mailbox_available,
        layer.sdo_available,
        layer.working_counter_increment,
    ) == EXPECTED_PROPERTIES[state]


def test_al_state_register_values() -> None:
    assert [int(s) for s in (INIT, PRE_OP, BOOT, SAFE_OP, OP)] == [1, 2, 3, 4, 8]
