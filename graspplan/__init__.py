"""graspplan: grasp and fixture planning with exact-cone quality functions.

The library never prints and never imports the command-line layer; see ``graspplan.cli``
(the top-level ``cli/`` folder) for the ``graspplan`` command.
"""

__version__ = "0.1.0"
