"""Subcommands of `slingctl`: each module defines ``register(subparsers)``.

A module's parser sets ``run=function(args) -> int``; raise SlingctlError for user errors.
:data:`COMMANDS` names every command with its one-line help, so that ``slingctl --help`` and
``--version`` list them without importing any (see :func:`slingctl.cli.build_parser`).
"""

#: Every command (module name) and its one-line help, in the order ``slingctl --help`` lists them.
COMMANDS = {
    "analysis": "run an analysis (figures, tables, numbers) into a results folder",
    "bode": "frequency response per regime, loop margins of the tension-line loop",
    "closedloop": "the spider reels its tension line under a PID (SSP co-simulation)",
    "damping": "regime poles and equivalent second-order damping of a launch",
    "dashboard": "serve the interactive step-response dashboard locally",
    "design": "nearest design meeting a specification, feasibility maps, Pareto front",
    "fmu": "print where the FMUs are, or export them for other tools",
    "launch": "run one launch and write its outputs as CSV",
    "metrics": "step-response metrics of a launch (both conventions)",
    "params": "list parameters, units, defaults, valid ranges",
    "report": "write the launch report (HTML, Markdown, JSON) into a folder",
    "rlocus": "parameter root locus: each regime's poles as one parameter varies",
    "sobol": "Sobol indices with confidence intervals from a large Saltelli sample, on local "
             "processes or a Dask cluster",
    "sweep": "launch a grid or sample of parameter sets in parallel, one row of metrics per set",
    "synth": "synthesise a controller on the linear arrest (pidtune, place, lqr) and verify it "
             "on the nonlinear web",
    "table2": "reproduce the paper's Table 2 with relative errors",
}

#: Commands that may run a local process pool: with ``--workers`` the command line starts the
#: pool's fork server before importing them.
LOCAL_POOL_COMMANDS = ("sweep", "sobol", "closedloop", "synth")
