# Two UR5e arms on 0.25 m pedestals at x = +-0.6 m, facing each other across the
# assembly on the floor (a UR5e's wrist is bulkier than a UR5's: 0.1 m further
# apart than the paper's UR5), each with a tool changer: a stand behind its base where
# its flange docks, pointing down, to leave one tool and take another. Both stands
# carry the same tools, so --tool auto may give either arm any of them.
# The stands' bodies are obstacles, below the tools that hang from the dock.
format: furniplan-cell
format_version: "1.1"
name: ur5e-changers
arms:
  A:
    model: ur5e
    base: [0.6, 0.0, 0.25]
    pedestal_m: 0.25
    tool_changer:
      stand_m: [0.95, 0.0, 0.35]   # the docked flange's centre, metres
      yaw_deg: 0
      tools: [suction:30, suction:20, 2f85]
      change_s: 8.0                # undock, lock the next tool on, check it
  B:
    model: ur5e
    base: [-0.6, 0.0, 0.25]
    pedestal_m: 0.25
    tool_changer:
      stand_m: [-0.95, 0.0, 0.35]
      yaw_deg: 180
      tools: [suction:30, suction:20, 2f85]
      change_s: 8.0
surface:
  kind: floor
obstacles:
  - name: tool stand A
    centre_m: [0.95, 0.0, 0.05]
    size_m: [0.2, 0.2, 0.1]
  - name: tool stand B
    centre_m: [-0.95, 0.0, 0.05]
    size_m: [0.2, 0.2, 0.1]
