"""The trace columns of the cycle's record of a tick."""

from cocarry.info import _kinds
from cocarry.model.explicit import ActiveIntention
from cocarry.types import IntentionKind

TAKE, NARROW, ROUTE = (
    IntentionKind.TAKE_CONTROL,
    IntentionKind.NARROW_PASSAGE,
    IntentionKind.ROUTE_NOT_ALLOWED,
)


def test_intention_kinds_are_sorted_joined_and_follow_each_new_tuple():
    a = (ActiveIntention(TAKE, 0.0, 5.0), ActiveIntention(ROUTE, 1.0, 9.0, inferred=True))
    b = (ActiveIntention(NARROW, 0.0, 5.0, inferred=True),)
    equal_to_a = a[:1] + a[1:]  # another tuple, the same intentions
    for _ in range(2):  # alternating: the texts are remembered for the last tuple only
        assert _kinds(a, inferred_only=False) == "route_not_allowed+take_control"
        assert _kinds(a, inferred_only=True) == "route_not_allowed"
        assert _kinds(b, inferred_only=False) == _kinds(b, inferred_only=True) == "narrow_passage"
        assert _kinds(equal_to_a, inferred_only=True) == "route_not_allowed"
        assert _kinds((), inferred_only=False) == ""
    only_pressed = (ActiveIntention(TAKE, 0.0, 5.0),)
    assert _kinds(only_pressed, inferred_only=True) == ""
