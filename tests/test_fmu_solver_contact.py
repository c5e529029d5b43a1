"""The FMU's integrator (fmu_src/solver.c) on a contact problem that the web model does not pose.

The web's lines stay taut or slack for at least 0.15 ms, longer than any internal step, so its
results cannot show whether the switch location would miss a line that goes taut and slack again
inside one step. ``tests/solver_contact_driver.c`` links the solver alone against a unit harmonic
oscillator whose amplitude just exceeds the reach of two one-sided springs (at x = ±c): each peak
touches a spring briefly, 32 switches in 50 s. The reference is scipy's DOP853 at rtol 1e-12,
restarted at each switch found by its event location (steps of at most 5 ms, far shorter than a
contact). The solver at tolerance 1e-6 must find every switch and end within 1.5e-3 of the
reference: measured 6e-5 to 1.03e-3, the largest for the stiffest springs with c = 0.99, whose
contacts are long enough to have been found before the interior check too. Before it, the
brief contacts (c = 0.999) were found 4 to 22 times of 32.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[1]
DRIVER = Path(__file__).with_name("solver_contact_driver.c")
T_END = 50.0
TOLERANCE = 1e-6
END_STATE_BOUND = 1.5e-3  # measured: at most 1.03e-3 over the cases below


@pytest.fixture(scope="module")
def driver(tmp_path_factory) -> Path:
    output = tmp_path_factory.mktemp("contact") / "solver_contact_driver"
    command = ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Werror",
               f"-I{ROOT / 'fmu_src'}", str(DRIVER), str(ROOT / "fmu_src" / "solver.c"),
               str(ROOT / "fmu_src" / "dense.c"),
               "-lm", "-o", str(output)]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return output


def reference(k: float, c: float) -> tuple[np.ndarray, int]:
    """End state (x, v) at T_END and the number of switches, by restarting DOP853 at each."""
    t, state, inside, switches = 0.0, np.array([0.0, 1.0]), False, 0
    while t < T_END:
        def rhs(_t, s, inside=inside):
            spring = k * (s[0] - np.sign(s[0]) * c) if inside else 0.0
            return [s[1], -s[0] - spring]

        def switch(_t, s):
            return abs(s[0]) - c
        switch.terminal, switch.direction = True, (-1.0 if inside else 1.0)
        result = solve_ivp(rhs, (t, T_END), state, method="DOP853", rtol=1e-12, atol=1e-14,
                           events=switch, max_step=5e-3)
        if result.status == 1:
            t, state = result.t_events[0][0], result.y_events[0][0]
            inside, switches = not inside, switches + 1
        else:
            t, state = T_END, result.y[:, -1]
    return state, switches


@pytest.mark.parametrize("k, c", [(10.0, 0.999), (100.0, 0.999), (10.0, 0.99), (100.0, 0.99)])
@pytest.mark.parametrize("communication_step", [50.0, 0.7])
def test_every_brief_contact_is_found(driver, k, c, communication_step):
    expected, expected_switches = reference(k, c)
    result = subprocess.run([str(driver), str(TOLERANCE), str(T_END), str(k), str(c),
                             str(communication_step)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    x, v, switches, _steps = result.stdout.split()
    assert expected_switches == 32
    assert int(switches) == expected_switches
    error = np.abs(np.array([float(x), float(v)]) - expected).max()
    assert error < END_STATE_BOUND, (error, expected)
