"""The real swinging spring: massive coil, finite bob, losses (``SpringOptions``).

``options`` (what the real spring adds, light: no MuJoCo), ``geometry`` (the hanging coil's
numbers: node masses, segment lengths, the pivot height), ``build`` (the ``MjSpec`` edits that
replace the point mass by the chain) and ``engine`` (its run on the shared MuJoCo runner,
:mod:`swingspring_mj.core._mujoco_runner`). The package's ``__init__`` imports none of them.
"""
