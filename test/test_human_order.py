"""Unit tests of the human node's ordering logic (no ROS)."""

import time

import pytest

from tiago_routine.errors import InvalidOrderError, TiagoRoutineError
from tiago_routine.operations.human_order import (
    HumanOrder,
    ask_valid_order,
    order_problem,
    parse_order,
)

IDS = (1, 2, 3)


def test_random_orders_are_permutations_and_vary():
    chooser = HumanOrder(IDS, seed=1)
    orders = {tuple(chooser.all_objects()) for _ in range(60)}
    assert all(sorted(order) == list(IDS) for order in orders)
    assert len(orders) == 6, "60 draws should hit all 3! orders"


def test_same_seed_same_orders():
    first, second = HumanOrder(IDS, seed=42), HumanOrder(IDS, seed=42)
    assert [first.all_objects() for _ in range(5)] == [second.all_objects() for _ in range(5)]
    assert [first.one_object() for _ in range(5)] == [second.one_object() for _ in range(5)]


def test_single_choice_in_range_and_covers_all():
    chooser = HumanOrder(IDS, seed=3)
    picks = [chooser.one_object() for _ in range(100)]
    assert set(picks) == set(IDS)


def test_fixed_order_is_returned_and_walked_cyclically():
    chooser = HumanOrder(IDS, fixed_order=(3, 1, 2))
    assert chooser.all_objects() == [3, 1, 2]
    assert chooser.all_objects() == [3, 1, 2]
    assert [chooser.one_object() for _ in range(4)] == [3, 1, 2, 3]


@pytest.mark.parametrize("bad", [(1, 1, 2), (1, 2), (1, 2, 3, 4), (0, 1, 2), (4, 5, 6), ()])
def test_fixed_order_must_be_a_permutation(bad):
    with pytest.raises(InvalidOrderError, match="not a permutation"):
        HumanOrder(IDS, fixed_order=bad)


def test_no_ids_is_an_error():
    with pytest.raises(TiagoRoutineError):
        HumanOrder(())


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("3,1,2", (3, 1, 2)),
        ("[2, 3, 1]", (2, 3, 1)),
        ("1 2 3", (1, 2, 3)),
        ([3, 2, 1], (3, 2, 1)),
        ("", None),
        (None, None),
        ("  ", None),
    ],
)
def test_parse_order(text, expected):
    assert parse_order(text) == expected


@pytest.mark.parametrize("bad", ["1,a,3", "1.5,2,3", [1, "x"], [True, 2, 3], 3, {"a": 1}])
def test_parse_order_rejects_non_integers(bad):
    with pytest.raises(InvalidOrderError, match="order must be"):
        parse_order(bad)


@pytest.mark.parametrize(
    ("ids", "problem"),
    [
        ([3, 1, 2], ""),
        ([], "an empty order"),
        ([1, 2, 9], "unknown ids [9]"),
        ([1, 1, 2], "ids [1] more than once"),
        ([1, 2], "ids [3] missing"),
    ],
)
def test_order_problem_names_what_is_wrong(ids, problem):
    found = order_problem(ids, (1, 2, 3))
    assert (found == "") if not problem else (problem in found)


def test_bad_answers_are_asked_again_then_refused_with_every_reason():
    answers = iter([[1, 1, 2], [1, 2, 9], [2, 3, 1]])
    assert ask_valid_order(lambda: next(answers), (1, 2, 3), 3, 1.0) == [2, 3, 1]
    answers = iter([[1, 1, 2], [1, 2, 9], []])
    with pytest.raises(InvalidOrderError) as error:
        ask_valid_order(lambda: next(answers), (1, 2, 3), 3, 1.0)
    for reason in ("ask 1: ids [1] more than once", "ask 2: unknown ids [9]", "ask 3: an empty"):
        assert reason in str(error.value)


def test_a_human_node_that_never_answers_is_timed_out():
    def hang():
        time.sleep(5.0)

    began = time.monotonic()
    with pytest.raises(InvalidOrderError, match=r"ask 2: no answer within 0\.2 s"):
        ask_valid_order(hang, (1, 2, 3), 2, 0.2)
    assert time.monotonic() - began < 1.0


def test_a_failing_service_is_a_reason_not_a_crash():
    def fail():
        raise TiagoRoutineError("/human_objects_srv failed: connection refused")

    with pytest.raises(InvalidOrderError, match="connection refused"):
        ask_valid_order(fail, (1, 2, 3), 1, 1.0)
