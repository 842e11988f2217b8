# The paper's cell (Payne et al. 2019): two UR5 arms on 0.25 m pedestals at
# x = +-0.5 m, facing each other across the assembly, which stands on the floor.
# `furniplan plan DIR --cell examples/cells/paper.yaml` gives the same plan.json
# as `furniplan plan DIR`: this is the default cell, written out.
format: furniplan-cell
format_version: "1.0"
name: paper
arms:
  A:
    model: ur5
    base: [0.5, 0.0, 0.25]   # the mounting face's centre, metres
    pedestal_m: 0.25         # from the floor up to the base
    # no yaw_deg: the arm faces the work centre (x = y = 0)
    # no payload_kg: the UR5's 5 kg; no joint_limits_deg: the maker's
    # no tools: the default offer (the cup of --cup, a 20 mm cup, the Robotiq 2F-85)
  B:
    model: ur5
    base: [-0.5, 0.0, 0.25]
    pedestal_m: 0.25
surface:
  kind: floor
