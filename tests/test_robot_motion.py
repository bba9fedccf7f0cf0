"""Motion plans: commands, wheel steps and trapezoid timing against hand-computed cases.

The hand-computed cases use a robot with round numbers: wheels of circumference 1 m and 1000
steps per revolution (1000 steps per metre), 0.5 m cells, a wheel base of 4 / pi m (a 45 degree
turn rolls each wheel (pi / 4) x (2 / pi) = 0.5 m = 500 steps), at most 500 steps/s and 1000
steps/s^2 (the ramp to full speed takes 500^2 / (2 x 1000) = 125 steps and 0.5 s).
"""

from __future__ import annotations

import math

import pytest

from qpath.errors import InputError
from qpath.robot.motion import (
    MotionConfig,
    firmware_us,
    plan_moves,
    plan_path,
    ramp_table,
    trapezoid_seconds,
)

ROUND = MotionConfig(
    cell_size=0.5,
    wheel_diameter=1 / math.pi,
    wheel_base=4 / math.pi,
    steps_per_rev=1000,
    max_step_rate=500.0,
    accel=1000.0,
)


def test_a_straight_run_of_three_cells_is_one_trapezoid():
    plan = plan_path([(5, 0), (4, 0), (3, 0), (2, 0)], heading=0, config=ROUND)
    [command] = plan.commands
    assert (command.op, command.value, command.diagonal) == ("advance", 3, False)
    assert command.left_steps == command.right_steps == 1500  # 1.5 m x 1000 steps/m
    # 0.5 s up, 0.5 s down (125 steps each), 1250 steps at 500 steps/s = 2.5 s
    assert plan.seconds == pytest.approx(3.5)


def test_a_90_degree_turn_rolls_the_wheels_opposite_ways():
    plan = plan_path([(5, 5), (5, 6)], heading=0, config=ROUND)  # facing N, next cell is E
    turn, advance = plan.commands
    assert (turn.op, turn.value, turn.degrees) == ("rotate", 2, 90)
    assert (turn.left_steps, turn.right_steps) == (1000, -1000)  # 2 x 500, clockwise
    assert turn.seconds == pytest.approx(0.5 + 0.5 + 750 / 500)
    assert advance.left_steps == 500 and advance.seconds == pytest.approx(1.0 + 250 / 500)
    left = plan_path([(5, 5), (5, 4)], heading=0, config=ROUND).commands[0]
    assert (left.value, left.left_steps, left.right_steps) == (-2, -1000, 1000)


def test_a_diagonal_move_is_sqrt2_cells():
    plan = plan_path([(5, 5), (4, 6)], heading=1, config=ROUND)  # already facing NE
    [command] = plan.commands
    assert command.diagonal and command.value == 1
    assert command.left_steps == command.right_steps == round(500 * math.sqrt(2)) == 707
    assert plan.seconds == pytest.approx(1.0 + (707 - 250) / 500)


def test_a_short_move_never_reaches_full_speed():
    assert trapezoid_seconds(100, 500.0, 1000.0) == pytest.approx(2 * math.sqrt(100 / 1000))
    assert trapezoid_seconds(250, 500.0, 1000.0) == pytest.approx(1.0)  # just touches the top
    assert trapezoid_seconds(0, 500.0, 1000.0) == 0.0


def test_a_mixed_path_adds_up_turn_by_turn():
    path = [(5, 5), (4, 5), (3, 5), (3, 6), (2, 7)]
    plan = plan_path(path, heading=0, config=ROUND)
    ops = [(c.op, c.value) for c in plan.commands]
    assert ops == [("advance", 2), ("rotate", 2), ("advance", 1), ("rotate", -1), ("advance", 1)]
    assert plan.seconds == pytest.approx(2.5 + 2.5 + 1.5 + 1.5 + (1.0 + 457 / 500))
    assert plan.final_heading == 1
    unmerged = plan_path(path, heading=0, config=ROUND, merge=False)
    assert [(c.op, c.value) for c in unmerged.commands][:2] == [("advance", 1), ("advance", 1)]


def test_table_moves_drive_backwards_and_skip_hits():
    plan = plan_moves([(0, -1), (0, -1), (1, 0), (1, 1)], heading=0, config=ROUND)
    ops = [(c.op, c.value, c.left_steps) for c in plan.commands]
    assert ops == [("advance", -2, -1000), ("rotate", 2, 1000), ("advance", 1, 500)]
    assert plan.final_heading == 2


def test_firmware_ramp_replays_the_trapezoid():
    ramp = ramp_table(ROUND)
    assert len(ramp) < 130 and ramp[0] == round(1e6 * math.sqrt(2 / 1000))
    assert sum(ramp) / 1e6 == pytest.approx(0.5, abs=0.01)  # rate / accel
    assert firmware_us(1500, ROUND, ramp) / 1e6 == pytest.approx(3.5, abs=0.01)


def test_defaults_are_a_28byj48_class_robot():
    config = MotionConfig()
    assert config.steps_per_rev == 4096
    assert config.advance_steps(1, diagonal=False) == round(0.2 * 4096 / (math.pi * 0.065))


@pytest.mark.parametrize(
    "kwargs",
    [{"cell_size": 0}, {"wheel_diameter": -1}, {"accel": float("nan")}, {"steps_per_rev": 0}],
)
def test_bad_motion_settings_are_input_errors(kwargs):
    with pytest.raises(InputError):
        MotionConfig(**kwargs)


def test_a_path_that_jumps_is_an_input_error():
    with pytest.raises(InputError, match="not neighbours"):
        plan_path([(0, 0), (0, 2)])
