preset: al5d
links_mm: {shoulder_elbow: 146.5, elbow_wrist: 186.5, wrist_tool: 100}
tool_target_mm: null
servos:
  shoulder: {gain_deg_per_us: -0.093, offset_deg: 88.2, min_us: 600, max_us: 2400}
