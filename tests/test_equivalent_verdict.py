"""One rule for an equivalent second-order estimate that does not stand for its launch (issue 23
item 8): `slingctl damping` (text and JSON), the report (Markdown and JSON) and the dashboard's
table give the same verdict and message, slingctl.equivalent.does_not_apply, and no number
where it does not apply; the least-squares fit's rms residual that decides it is recomputed
here from python-control's step response of the fitted system."""

import json
import math

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from slingctl.cli import main
from slingctl.dashboard import tables
from slingctl.dashboard.run import analyse
from slingctl.equivalent import LEAST_SQUARES_RESIDUAL, does_not_apply, equivalent_second_order
from slingctl.parameters import resolve
from slingctl.report import build_report, render_markdown
from slingctl.simulator import Simulator
from slingctl.validity import check_launch

LEAST_SQUARES = 2  # its place in the list of estimates


def independent_rms(trajectory, zeta, wn) -> float:
    """The rms residual, as a fraction of the step to the rest point, of the launch against
    python-control's step response of wn^2 / (s^2 + 2 zeta wn s + wn^2) from y(0)."""
    free = trajectory.time >= trajectory.release_time
    t = trajectory.time[free] - trajectory.release_time
    y = trajectory.y[free]
    _, s = control.step_response(control.tf([wn ** 2], [1.0, 2 * zeta * wn, wn ** 2]), T=t)
    step = 0.0 - y[0]
    return float(np.sqrt(np.mean(((y[0] + step * s) - y) ** 2)) / abs(step))


@settings(max_examples=4, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(drag=st.floats(0.3, 4.0), radial=st.floats(0.5, 2.0))
@example(drag=1.0, radial=1.0)  # Simulation 1: the fit leaves 7.55 % of the step unexplained
def test_every_surface_gives_the_one_verdict(fmu_paths, capsys, drag, radial):
    fmu = fmu_paths[2]
    overrides = {"web.dragScale": drag, "radial.stiffnessScale": radial}
    values = resolve(fmu, "sim1", overrides)
    with Simulator(fmu) as sim:
        trajectory = sim.launch(values, stop_time=0.2, output_interval=1e-4)
        valid = check_launch(trajectory, sim.variables).valid
        fit = equivalent_second_order(trajectory)[LEAST_SQUARES]
        if math.isfinite(fit.zeta):  # the rule's input, computed another way
            rms = independent_rms(trajectory, fit.zeta, fit.wn)
            assert rms == pytest.approx(fit.rms, rel=1e-6)
            assume(abs(rms - LEAST_SQUARES_RESIDUAL) > 1e-3)  # no verdict on a knife's edge
            rejected = not valid or rms > LEAST_SQUARES_RESIDUAL
        else:
            rejected = True
        message = does_not_apply(fit, valid)
        assert bool(message) == rejected
        report = build_report(sim, trajectory, None, settings={
            "preset": "sim1", "assignments": [], "stop_time": 0.2, "output_interval": 1e-4})
        dashboard_run = analyse(sim, values)
    argv = ["damping", "--fmu", str(fmu), "--set", f"web.dragScale={drag!r}", "--set",
            f"radial.stiffnessScale={radial!r}"]
    # slingctl damping, text: no number, the message in the note column
    assert main(argv) == 0
    line = next(row for row in capsys.readouterr().out.split("equivalent second-order")[1]
                .splitlines() if row.strip().startswith("least-squares"))
    if rejected:
        assert line.split()[1:3] == ["n/a", "n/a"] and line.rstrip().endswith(message)
    else:
        assert line.split()[1] == f"{fit.zeta:.3f}" and "does not apply" not in line
    # slingctl damping --json
    assert main(argv + ["--json"]) == 0
    data = json.loads(capsys.readouterr().out)["equivalent"][LEAST_SQUARES]
    assert data["does_not_apply"] == message
    assert (data["zeta"] is None) == rejected
    # the report, Markdown and JSON
    row = next(r for r in render_markdown(report).splitlines() if r.startswith("| least-squares"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    if rejected:
        assert cells[1:3] == ["n/a", "n/a"] and cells[-1] == message
    else:
        assert cells[1] == f"{fit.zeta:.3f}"
    model = report.data["equivalent_second_order"]["model"][LEAST_SQUARES]
    assert model["does_not_apply"] == message and (model["zeta"] is None) == rejected
    # the dashboard (its own 0.25 ms grid): the same rule and message on its estimate
    shown = dict(tables.equivalents_table({"current": dashboard_run}).rows)["least-squares"][1]
    own = does_not_apply(dashboard_run.equivalents[LEAST_SQUARES], dashboard_run.validity.valid)
    assert bool(own) == rejected
    assert shown.text == (own or f"ζ = {dashboard_run.equivalents[LEAST_SQUARES].zeta:.3f}, "
                                 f"ωn = {dashboard_run.equivalents[LEAST_SQUARES].wn:.0f} rad/s")
