"""The commands, one module each, named as the command (``screw scan`` is :mod:`screwcli.cli.commands.scan`).

Each module defines one click command of its own name; :data:`screwcli.cli.COMMANDS` lists them and the group
imports a module only when its command runs or shows its own ``--help``. What several commands share is in
:mod:`screwcli.cli.driver`; what they hand a renderer, in :mod:`screwcli.cli.results`. A command module is
named after the library module it calls where there is one (``commands.scan`` calls ``analysis.scan``): the
folder tells them apart, and only the group imports a command module.
"""
