"""What a tool's grasp search answers, whichever the tool (``GraspSearch``): the
grasps of a part at its final pose, best first, and why there are none. The cup's
is ``suction.cup_grasps.CupSearch``, the jaws' ``jaws.antipodal.JawSearch``;
``tool_grasps.search_for`` gives a tool's."""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from furniplan.geometry.assembly import Assembly
    from furniplan.geometry.part import Part
    from furniplan.geometry.touching import Touching
    from furniplan.grasps.grasp import GraspCandidate
    from furniplan.grasps.grasp_options import Friction, GraspOptions


class GraspSearch(Protocol):
    """One tool's grasp search."""

    def candidates(
        self, part: Part, assembly: Assembly, present: tuple[str, ...] | None, options: GraspOptions
    ) -> tuple[GraspCandidate, ...]:
        """The grasps of ``part`` at its final pose, best first, with the parts
        ``present`` (None: all the others) as obstacles."""
        ...

    def why_none(
        self,
        part: Part,
        assembly: Assembly,
        present: tuple[str, ...] | None,
        contacts: Touching | None,
        friction: Friction,
    ) -> tuple[str, bool]:
        """Why ``candidates`` finds nothing ("" when it finds a grasp), and whether that
        is proven (a fact of the part's shape, weight and the tool) or only the end of
        the finite sample tried."""
        ...
