"""A small frame planned with parallel jaws, shared by the gripper, output and browser tests.

Two posts and a rail 18 × 30 mm, too narrow for the 30 mm cup, so the rail
needs jaws; planned as it stands, it takes seconds.
"""

from __future__ import annotations

from fixtures_geometry import assembly_from_meshes, box_between

from furniplan.geometry import Assembly
from furniplan.plan import Plan
from furniplan.plan_options import plan_config
from furniplan.sequence import plan_disassembly
from furniplan.two_arm import plan_two_arm_assembly


def frame_assembly() -> Assembly:
    """Posts ``post_a``, ``post_b`` and the narrow ``rail`` across their tops."""
    return assembly_from_meshes(
        "frame",
        {
            "post_a": box_between([-0.15, -0.02, 0], [-0.11, 0.02, 0.25]),
            "post_b": box_between([0.11, -0.02, 0], [0.15, 0.02, 0.25]),
            "rail": box_between([-0.11, -0.009, 0.22], [0.11, 0.009, 0.25]),
        },
    )


def plan_with_tools(asm: Assembly, tool: str) -> Plan:
    """The two-arm plan of ``asm`` with ``--tool tool`` ("2f85", "A=suction,B=2f85")."""
    config = plan_config({"tool": tool, "orientation": "as-is"}, timeout_s=300.0)
    return plan_two_arm_assembly(asm, plan_disassembly(asm, config), None, config)
