"""Subcommands of `slingctl`: each module defines ``register(subparsers)``.

A module's parser sets ``run=function(args) -> int``; raise SlingctlError for user errors.
"""

#: Commands that may run a local process pool: with ``--workers`` the command line starts the
#: pool's fork server before importing them.
LOCAL_POOL_COMMANDS = ("sweep", "sobol", "closedloop", "synth")
