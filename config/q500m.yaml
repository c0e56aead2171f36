# q500m_base: the Quickie Q500M base driver. Give config/q500m_envelope.yaml (the envelope) after this file.
q500m_base:
  ros__parameters:
    backend: fake             # fake: the pymunk chair; luci: the LUCI payload (needs luci_messages)
    initial_pose: [0.0, 0.0, 0.0]
    scenario: ""              # the fake base's world (obstacles, terrain, hills); empty: open flat ground
    world_frame: map
    base_frame: base_link
    mass: 250.0               # kg: chair with batteries about 150 [M, approximate] plus a 100 kg patient [C]
    odom_rate: 50.0
    use_stamped_cmd_vel: false
