"""Subcommands of `slingctl`: each module defines ``register(subparsers)``.

A module's parser sets ``run=function(args) -> int``; raise SlingctlError for user errors.
"""
