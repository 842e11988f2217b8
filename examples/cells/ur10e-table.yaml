# Two UR10e arms bolted to the top of a 0.75 m table, 1.6 m apart, facing each
# other across the assembly in the middle of the table. Parts wait on the table
# top, on either side of the assembly; a fixture block stands at one corner.
# Heights are from the table's top (z = 0 in the plan); the floor is 0.75 m below.
format: furniplan-cell
format_version: "1.0"
name: ur10e-table
arms:
  A:
    model: ur10e
    base: [0.8, 0.0, 0.0]    # on the table top, no pedestal
    yaw_deg: 0               # it stretches along -x, towards the assembly
    tools: [suction:30, suction:20, 2f85]
  B:
    model: ur10e
    base: [-0.8, 0.0, 0.0]
    yaw_deg: 180
    tools: [suction:30, suction:20, 2f85]
surface:
  kind: table
  height_m: 0.75
  outline_m: [[-1.3, -0.9], [1.3, 0.9]]
obstacles:
  - name: fixture block
    centre_m: [1.15, 0.75, 0.1]
    size_m: [0.2, 0.2, 0.2]
