"""Sub-commands of the ``symswim`` command line, one module per capability.

A module here defines ``register(subparsers)``; :func:`symswim.cli.build_parser` calls every
one (in alphabetical order of module name, ``core`` first). Keep module-level imports light:
heavy imports belong inside the command functions.
"""
