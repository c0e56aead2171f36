# The paper's three mission profiles in the simulated field hospital (config/field_hospital.yaml).
# Each is a sequence of goals (place names, or [x, y] world metres) sent on /goal_pose, the next once
# the previous is reached, within timeout seconds for the whole mission. They chain: intake ends in
# module_a, where the transfer starts; the transfer ends in module_d, where egress starts.
missions:
  intake:        # exterior triage / arrival zone -> a treatment module
    start: triage
    goals: [module_a_door, module_a]
    timeout: 150.0
  transfer:      # module -> module (intra-facility transfer)
    start: module_a
    goals: [module_a_door, module_d_door, module_d]
    timeout: 200.0
  egress:        # treatment module -> discharge / evacuation zone
    start: module_d
    goals: [module_d_door, discharge]
    timeout: 150.0
