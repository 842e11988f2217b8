"""Parallel jaws' antipodal grasps (``antipodal``, placed where the part is; its
intrinsic search ``search``): opposite face pairs (``pairs``, by ray casting ``rays``),
the pads' contact (``contact``, its pad points' segments tested by
``segment_kernel``) and compliance (``pads``), friction (``friction``), the pads
slid along a thin part (``slides``), and the fingers' clearance (``clearance``)."""
