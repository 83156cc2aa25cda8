"""What the aero tools say of a bad file: one AeroInputError, on one line, naming every problem."""

import pytest

from orchestrator.aero.errors import AeroInputError


def refusal(check, *arguments) -> str:
    """The message of the AeroInputError that check(*arguments) raises."""
    with pytest.raises(AeroInputError) as info:
        check(*arguments)
    return str(info.value)


def assert_names_every_problem(message: str, expected) -> None:
    """`message` names each problem of `expected`, all at once on one line."""
    for problem in expected:
        assert problem in message
    assert "\n" not in message
