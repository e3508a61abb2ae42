"""Stage 1 and the embedded spatial parser on language outside Table 4."""

import pytest

from uc_evt_bench.hievt.goal import Component, GoalRange
from uc_evt_bench.hievt.semantics import parse_target
from uc_evt_bench.hievt.spatial import parse_spatial

GR = GoalRange()


@pytest.mark.parametrize("text, category, attributes", [
    ("Get closer to the blue car", "car", ("blue",)),  # the paper's example
    ("Follow the tall man in the red shirt", "person", ("tall", "red")),
    ("Keep the woman in grey on the left", "person", ("grey",)),
    ("Stay behind that guy", "person", ()),
    ("Track the pedestrian with the yellow umbrella", "person", ("yellow",)),
    ("Move a short distance closer", None, ()),  # "short" describes the distance, not a target
])
def test_target_category_and_attributes(text, category, attributes):
    target = parse_target(text)
    assert (target.category, target.attributes) == (category, attributes)


@pytest.mark.parametrize("text, rho, theta", [
    ("not so close", Component("relative", 150.0), None),
    ("You're too far from him", Component("relative", -150.0), None),
    ("don't get any closer", Component("keep"), None),
    ("come a bit closer", Component("relative", -90.0), None),  # "a bit": 0.6 of a 150 cm step
    ("move much further back", Component("relative", 225.0), None),  # "much": 1.5 steps
    ("move 1 meter closer", Component("relative", -100.0), None),
    ("stay 3 meters away", Component("absolute", 300.0), None),
    ("he is too far to the left", None, Component("relative", 20.0)),
    ("keep him on the far right", None, Component("absolute", 20.0)),
    ("move left, no, right", None, Component("relative", 20.0)),  # the later clause wins
    ("shift him 10 degrees to the right", None, Component("relative", 10.0)),
    ("keep the person right in the middle", None, Component("absolute", 0.0)),  # "right" is not the side here
    ("get closer and keep him on the left", Component("relative", -150.0), Component("absolute", -20.0)),
    ("back off but keep the same direction", Component("relative", 150.0), Component("keep")),
    # a negated keep or centre says nothing, and the clause's other cue stands (before session 38: AttributeError)
    ("not in the center, move a bit closer", Component("relative", -90.0), None),
    ("do not keep the same direction", None, None),
    # a quantity starts a word, and a number word stands apart from its unit: "am" is no "a m" (100 cm)
    ("I am on your left", None, Component("absolute", -20.0)),
    ("someone steps in, keep left", None, Component("absolute", -20.0)),
    ("stay 3m away", Component("absolute", 300.0), None),
    ("move half a meter closer", Component("relative", -50.0), None),
])
def test_spatial_meaning(text, rho, theta):
    meaning = parse_spatial(text, GR)
    assert (meaning.rho, meaning.theta) == (rho, theta)


@pytest.mark.parametrize("text", ["follow the man in the red shirt", "hello there", "asdf qwer zxcv"])
def test_no_directive_is_empty(text):
    assert parse_spatial(text, GR).empty
