"""Analyses of the slingshot web: one module per result, each writing a results folder.

Each analysis module defines

``add_arguments(parser)``
    Its own command-line options (beyond ``--out``, ``--quick`` and ``--fmu``), whose ``dest``
    names are keyword arguments of ``run``.
``run(out=None, *, quick=False, fmu=None, progress=SILENT, ...) -> dict``
    Computes the result, writes figures (PNG and SVG), tables (CSV, Markdown) and numbers (JSON)
    into ``out`` (default ``results/<name>/``) and returns a summary with the list of files;
    its steps and launches are shown on `progress` (:class:`slingctl.progress.Progress`).

They are run as ``slingctl analysis <name>`` or as the scripts in the repository's
``analysis/`` folder (both through `script`).  Shared pieces, one job each: `runs` (launches
read as step responses about the rest point), `shape` (the numbers behind the paper's words
about its curves), `claims` (the paper's Fig. 6/7 statements as checks), `sobol` (the Saltelli
sample and its indices) with `sobolsums` (their running sums), `fitting` (least squares with
Jacobian uncertainties), `field` (the measured launch) and `output` (the results folder); the
`models` analysis has `noise`, `likelihood`, `candidates`, `jointfit`, `selection`,
`profiles`, `recovery`, `crossvalidation`, `consequences`, `modelreport` and `modelfigures`.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from ..errors import SlingctlError

#: The analyses by command name, in the order the paper presents their results, with what each
#: computes (kept here so that listing them imports none).
ANALYSES = {
    "fig45": "Fig. 4/5: Simulations 1 and 2 against the field launch: y(t), x(t), x-y path, "
             "forces",
    "fig67": "Fig. 6/7: step metrics against multiples of Kr, Kt and Cw, reference and "
             "consistent formulations, and the paper's claims checked",
    "sensitivity": "Sobol first-order and total indices of the step metrics to Er, Et, Cw, x0, "
                   "y0, with confidence intervals and a convergence check",
    "fit": "Least-squares fit of Kr, Kt, Cw, x0 (any subset; also y0 and the release time) to "
           "the field launch, with uncertainties, residuals and metric errors",
    "formulations": "Reference versus consistent formulation: each artefact switched on its "
                    "own and all together, effect on the metrics",
    "models": "Candidate models fitted to both axes of the field launch, weighted by its noise: "
              "AIC/BIC selection, profiles, synthetic recovery, cross-validation, and what the "
              "selected model changes in the control conclusions",
}


def load(name: str) -> ModuleType:
    """The module of the analysis called `name`."""
    if name not in ANALYSES:
        raise SlingctlError(f"unknown analysis '{name}' (choose from {', '.join(ANALYSES)})")
    return importlib.import_module(f"{__name__}.{name}")
