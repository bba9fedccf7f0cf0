"""The run-time policy: Python, the numba kernels, the host C build and the 8051 build agree.

The host tests build the C export with gcc and check every state of the paper's and the richer
variant, in every run-time mode. Where ``sdcc`` and ``s51`` are installed (Debian ``sdcc`` and
``sdcc-ucsim``) the same source is built for the mcs51, must fit an 89C52 (8 KB code, 256 B RAM,
no external RAM), and its decisions, read back from the ``s51`` simulator, must match Python's.
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from qpath.robot import kernels
from qpath.robot.actions import Action
from qpath.robot.export import build_host, build_mcs51, c_sources, run_s51
from qpath.robot.motion import MotionConfig, firmware_us, ramp_table
from qpath.robot.policy import RobotPolicy, RuntimePolicy, Xorshift16, boltzmann_lut, decide
from qpath.robot.table import RobotTable
from qpath.robot.train import QUICK_CURRICULUM, train_table

RUNTIMES = {
    "greedy": RuntimePolicy("greedy"),
    "epsilon": RuntimePolicy("epsilon", 0.2),
    "boltzmann": RuntimePolicy("boltzmann", 9.5),
}


@pytest.fixture(scope="module")
def tables() -> dict[str, RobotTable]:
    """Quickly trained tables of both variants (int8), plus a random int16 paper table."""
    out = {
        v: train_table(v, seed=3, curriculum=QUICK_CURRICULUM).table for v in ("paper", "sensors")
    }
    values = np.random.default_rng(2).integers(-32767, 32768, size=(128, 6))
    out["paper-int16"] = RobotTable("paper", values, 1e-3, RuntimePolicy("boltzmann", 900.0), 7, 2)
    return out


def _python_lines(table: RobotTable) -> list[str]:
    greedy = "".join(str(int(np.argmax(row))) for row in table.values)
    policy = RobotPolicy(table)
    sampled = "".join(str(policy.decide(s)) for s in range(table.variant.n_states))
    return [greedy, sampled, sampled]


# --- PRNG and decisions --------------------------------------------------------------------------
def test_xorshift16_visits_every_nonzero_state_once_per_cycle():
    rng = Xorshift16(1)
    seen = {rng.next() for _ in range(65535)}
    assert len(seen) == 65535 and 0 not in seen and rng.state == 1


def test_boltzmann_lut_is_255_exp_and_stops_before_zero():
    lut = boltzmann_lut(10.0)
    assert lut[0] == 255 and lut[10] == round(255 / np.e) and lut[-1] >= 1
    assert round(255 * np.exp(-lut.size / 10.0)) == 0


def test_decisions_in_python_and_numba_are_identical(tables):
    for table in tables.values():
        for runtime in RUNTIMES.values():
            rng_py = Xorshift16(0xBEEF)
            rng_nb = 0xBEEF
            for state in list(range(table.variant.n_states)) * 3:
                row = table.values[state]
                action_nb, rng_nb = kernels.policy_decide(
                    row.astype(np.int64), runtime.mode_code, runtime.param, runtime.lut, rng_nb
                )
                assert decide(row, runtime, rng_py) == action_nb
                assert rng_py.state == rng_nb


def test_epsilon_and_boltzmann_sample_about_as_specified():
    row = np.array([10, 0, 0, 0, 0, 0])
    rng = Xorshift16(99)
    eps = [decide(row, RuntimePolicy("epsilon", 0.25), rng) for _ in range(20000)]
    # greedy 0.75 + 0.25 / 6 of the time
    assert np.mean(np.array(eps) == 0) == pytest.approx(0.75 + 0.25 / 6, abs=0.015)
    boltz = [decide(row, RuntimePolicy("boltzmann", 10.0), rng) for _ in range(20000)]
    expected = 1 / (1 + 5 * np.exp(-1))
    assert np.mean(np.array(boltz) == 0) == pytest.approx(expected, abs=0.015)


# --- host C build --------------------------------------------------------------------------------
needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")


@needs_gcc
@pytest.mark.parametrize("runtime", list(RUNTIMES))
@pytest.mark.parametrize("variant", ["paper", "sensors"])
def test_host_c_picks_the_same_action_as_python_for_every_state(tmp_path, tables, variant, runtime):
    table = tables[variant].with_policy(RUNTIMES[runtime])
    exe = build_host(table, tmp_path)
    lines = subprocess.run([exe], capture_output=True, text=True, check=True).stdout.splitlines()
    assert lines[:3] == _python_lines(table)
    assert len(lines[0]) == table.variant.n_states


@needs_gcc
def test_host_c_handles_int16_tables(tmp_path, tables):
    table = tables["paper-int16"]
    exe = build_host(table, tmp_path)
    lines = subprocess.run([exe], capture_output=True, text=True, check=True).stdout.splitlines()
    assert lines[:3] == _python_lines(table)


@needs_gcc
def test_c_drive_routine_steps_like_the_motion_plan(tmp_path, tables):
    """Every action from headings N and NE: wheel steps and waited time as motion.py says."""
    config = MotionConfig()
    ramp = ramp_table(config)
    exe = build_host(tables["paper"], tmp_path)
    lines = subprocess.run([exe], capture_output=True, text=True, check=True).stdout.splitlines()
    drives = [line for line in lines if line.startswith("drive ")]
    assert len(drives) == 12
    turn = config.rotate_steps(1)
    for line in drives:
        head, values = line.split(":")
        action, heading = (int(v) for v in head.split()[1:])
        left, right, waited, new_heading = (int(v) for v in values.split())
        a = Action(action)
        t = {Action.AHEAD_LEFT: -1, Action.BACK_LEFT: -1, Action.AHEAD_RIGHT: 1,
             Action.BACK_RIGHT: 1}.get(a, 0)  # fmt: skip
        d = -1 if a in (Action.BACK, Action.BACK_LEFT, Action.BACK_RIGHT) else 1
        assert new_heading == (heading + t) % 8
        move = config.advance_steps(1, diagonal=new_heading % 2 == 1)
        assert left == t * turn + d * move
        assert right == -t * turn + d * move
        expected_us = firmware_us(move, config, ramp) + (
            firmware_us(turn, config, ramp) if t else 0
        )
        assert waited == expected_us


def test_c_source_names_the_paper_policy_function_and_puts_the_table_in_code_memory(tables):
    header, source = c_sources(tables["paper"])
    assert (
        "uint8_t policy(uint8_t heading, uint8_t bearing, uint8_t hit_wall, uint8_t hit_obstacle);"
        in header
    )
    assert "static const int8_t QP_CODE qp_table[QP_N_STATES * QP_N_ACTIONS]" in source
    assert "#define QP_CODE __code" in source
    assert "uint8_t qp_drive(uint8_t action)" in source


# --- the 8051: sdcc and the s51 simulator --------------------------------------------------------
needs_sdcc = pytest.mark.skipif(
    shutil.which("sdcc") is None or shutil.which("s51") is None,
    reason="sdcc / s51 not installed (Debian packages sdcc and sdcc-ucsim)",
)


@needs_sdcc
@pytest.mark.parametrize(
    ("variant", "runtime"),
    [("paper", "boltzmann"), ("paper", "epsilon"), ("paper", "greedy"), ("sensors", "boltzmann")],
)
def test_mcs51_build_fits_the_89c52_and_the_simulator_agrees_on_every_state(
    tmp_path, tables, variant, runtime
):
    table = tables[variant].with_policy(RUNTIMES[runtime])
    build = build_mcs51(table, tmp_path)
    assert build.code_bytes <= 8192
    assert build.xram_bytes == 0
    assert build.iram_bytes + build.stack_bytes <= 256 and build.stack_bytes >= 24
    assert build.fits_89c52()
    lines = run_s51(build.ihx).splitlines()
    assert lines == _python_lines(table)
