"""How a tool comes to a part, grips it and leaves it: distances, times and speeds
of the straight tool lines near contact."""

PRE_GRASP_M = 0.10
"""Pre-grasp and lift distance: how far the tool stands back from (or lifts) the part."""

RETRACT_M = 0.10
"""How far the tool backs off along its axis after releasing a part."""

SUCTION_S = 0.3
"""Time for the vacuum to build up or vent (or the jaws to close or open)."""

TOOL_SPEED_M_S = 0.25
"""Largest tool speed along straight tool lines near contact: the whole insert, and the
stretch of an approach, lift, retract or entry line within ``CONTACT_ZONE_M`` of where
the tool or the part touches (UR's default linear speed)."""

FREE_TOOL_SPEED_M_S = 1.0
"""Largest tool speed along the rest of a straight tool line, away from contact (the
UR5's rated tool speed; the joint speed limits apply too)."""

CONTACT_ZONE_M = 0.03
"""How far from a contact a straight tool line keeps ``TOOL_SPEED_M_S``."""
