"""What the routine knows of the pick-up table: survey order, bodies with no tag, the tags a
pick must find."""

from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.operations.approach_poses import PickTable
from tiago_routine.operations.table_knowledge import TableKnowledge

TABLE = PickTable(0.0, 0.0, 0.45)
HEXAGON, TRIANGLE, CUBE = 1, 2, 3  # config/objects.yaml: 10, 3.25 and 5 cm high


def knowledge() -> TableKnowledge:
    return TableKnowledge(TABLE, load_catalog(), first_side="north")


def test_the_survey_goes_clockwise_unsurveyed_sides_first():
    known = knowledge()
    assert known.survey_order(CUBE, "") == ["north", "east", "south", "west"]
    known.surveyed.add("north")
    assert known.survey_order(CUBE, "north") == ["east", "south", "west", "north"]


def test_a_body_as_high_as_the_target_draws_the_survey_to_its_side():
    known = knowledge()
    known.surveyed.add("north")
    known.add_bodies([(0.0, -0.35, 0.05), (-0.35, 0.0, 0.10)])  # a cube south, a hexagon west
    assert known.survey_order(CUBE, "north")[:2] == ["south", "west"]
    assert known.survey_order(HEXAGON, "north")[:2] == ["west", "south"]
    assert known.survey_order(TRIANGLE, "north")[:2] == ["south", "west"]  # hinted: clockwise
    assert known.looks_like(TRIANGLE, 0.03) and not known.looks_like(CUBE, 0.03)


def test_bodies_are_kept_across_looks_until_a_tag_or_a_pick_explains_them():
    known = knowledge()
    known.add_bodies([(0.1, 0.1, 0.05), (-0.2, 0.0, 0.1)])
    known.add_bodies([(0.12, 0.1, 0.05)])  # the first again, 2 cm off; the second hidden
    assert known.untagged == [(0.12, 0.1, 0.05), (-0.2, 0.0, 0.1)]
    known.remember({CUBE: (-0.21, 0.01)}, "west")  # a tag on the second
    known.add_bodies([])
    assert known.untagged == [(0.12, 0.1, 0.05)]
    known.remember({HEXAGON: (0.3, 0.3)}, "west")
    known.picked(CUBE)
    assert CUBE not in known.seen and known.picked_from == [(-0.21, 0.01)]
    assert known.unseen([HEXAGON, TRIANGLE]) == (TRIANGLE,)


def test_a_pick_looks_for_the_near_tags_its_side_saw():
    known = knowledge()
    known.remember({CUBE: (0.0, 0.0), HEXAGON: (0.3, 0.0)}, "north")
    known.remember({TRIANGLE: (0.0, 0.4), 4: (2.0, 0.0)}, "east")
    assert known.neighbourhood(CUBE, "east", radius=0.5) == (CUBE, TRIANGLE)
    assert known.neighbourhood(CUBE, "north", radius=0.5) == (CUBE, HEXAGON)
    assert known.neighbourhood(CUBE, "south", radius=0.5) == (CUBE, HEXAGON, TRIANGLE)
