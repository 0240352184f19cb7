"""Physics of an assembly under gravity: equilibrium with friction, settled contacts, tilt margin, play.

`core.stability(parts, ...)` (core.physics.stability) is the entry point; docs/design.md, "Stability: the
model", says what is modelled and how.
"""
