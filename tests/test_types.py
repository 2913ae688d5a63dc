"""Records: frozen dataclasses that are quick to make, and otherwise dataclasses."""

import dataclasses
import inspect

import pytest

from cocarry.info import CycleInfo
from cocarry.sim.world import HumanAction, WorldState
from cocarry.types import Command, Formation, Perception, Pose2D, Twist2D, Wrench2D, record


@record
class Sample:
    a: float
    b: tuple[int, ...] = (1, 2)
    c: str = "x"


def test_a_record_is_a_frozen_slotted_dataclass_with_its_defaults():
    s = Sample(1.5)
    assert (s.a, s.b, s.c) == (1.5, (1, 2), "x")
    assert Sample(2.0, c="y") == Sample(a=2.0, b=(1, 2), c="y")
    assert Sample(1.0) != Sample(2.0)
    assert hash(Sample(1.0)) == hash(Sample(1.0))
    assert repr(s) == "Sample(a=1.5, b=(1, 2), c='x')"
    assert dataclasses.replace(s, c="z") == Sample(1.5, (1, 2), "z")
    assert not hasattr(s, "__dict__")
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.a = 3.0  # type: ignore[misc]


def _plain_twin(cls):
    """The frozen dataclass ``cls`` would be without :func:`record`."""
    fields = [
        (f.name, f.type, dataclasses.field(default=f.default)) for f in dataclasses.fields(cls)
    ]
    return dataclasses.make_dataclass(cls.__name__, fields, frozen=True)


def test_a_record_takes_its_arguments_as_the_dataclass_would():
    assert inspect.signature(Sample) == inspect.signature(_plain_twin(Sample))
    with pytest.raises(TypeError, match="missing 1 required positional argument: 'a'"):
        Sample()  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="unexpected keyword argument 'd'"):
        Sample(1.0, d=2)  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="takes from 2 to 4 positional arguments"):
        Sample(1.0, (), "", 4)  # type: ignore[call-arg]


@pytest.mark.parametrize(
    "cls", [Pose2D, Twist2D, Wrench2D, Perception, Command, HumanAction, WorldState, CycleInfo]
)
def test_the_records_of_a_tick_keep_the_dataclass_signature(cls):
    assert inspect.signature(cls) == inspect.signature(_plain_twin(cls))
    assert cls.__slots__ == tuple(f.name for f in dataclasses.fields(cls))


def test_the_same_values_make_equal_records_both_ways():
    p = Perception(1.0, Pose2D(1.0, 2.0), Pose2D(0.0, 0.0, 1.0), Wrench2D(1.0), buttons=(True,))
    assert p == dataclasses.replace(p)
    assert p.robot_twist == Twist2D() and p.handle is None
    assert Command(0.1, 0.2, Formation.IN_LINE).stopping is False


def test_a_record_refuses_what_it_cannot_set_directly():
    with pytest.raises(TypeError, match="default_factory"):

        @record
        class WithFactory:
            a: list = dataclasses.field(default_factory=list)

    with pytest.raises(TypeError, match="__post_init__"):

        @record
        class WithPostInit:
            a: float

            def __post_init__(self) -> None:
                pass


def test_a_record_pickles_and_copies_as_itself():
    import copy
    import pickle

    p = Perception(1.0, Pose2D(1.0, 2.0), Pose2D(0.0, 0.0, 1.0), Wrench2D(1.0), buttons=(True,))
    for twin in (copy.copy(p), copy.deepcopy(p), pickle.loads(pickle.dumps(p))):
        assert twin == p and type(twin) is Perception and type(twin.robot) is Pose2D
    assert copy.deepcopy(p).robot is not p.robot


def test_a_record_is_an_instance_of_its_class_only():
    s = Sample(1.0)
    assert type(s) is Sample and type(s).__mro__ == (Sample, object)
    with pytest.raises(dataclasses.FrozenInstanceError):
        object.__getattribute__(s, "__class__").__setattr__(s, "b", ())
