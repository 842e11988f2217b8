"""Disassembly sequence planning: which part leaves next, and how (paper, Alg. 1-2).

``planner.plan_disassembly`` plans; ``plan`` holds its values (``DisassemblyPlan``),
``explain`` its texts, ``orientation`` the resting poses. Import from the modules
themselves: this package imports nothing, so reading a plan back does not load
OMPL.
"""
