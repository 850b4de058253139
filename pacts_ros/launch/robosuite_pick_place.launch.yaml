# The composed robosuite PickPlace stack: a Panda arm (OSC_POSE) in robosuite, four learned
# pick_place skills, the planner.
#   ros2 launch pacts_ros robosuite_pick_place.launch.yaml   (or: pacts-ros launch pacts_ros ...)
#   pacts-ros launch pacts_ros robosuite_pick_place.launch.yaml container:=true
# container:=true runs the nodes as components of two component_container processes (see
# cube_packing.launch.yaml).
launch:
- arg: {name: seed, default: "0"}
- arg: {name: camera, default: "false"}
- arg: {name: models, default: models/robosuite_pick_place}
- arg: {name: state_source, default: beliefs}
- arg: {name: container, default: "false"}
# The expert moves one object in 6-12 s (120-240 control steps); 40 s leaves room for regrasps
# and a loaded machine. After every step the arm goes home (2 s).
- arg: {name: skill_timeout_s, default: "40.0"}
- arg: {name: max_step_failures, default: "3"}
# Samples (one every 6 steps) in a row a belief must show before the planner takes it.
- arg: {name: debounce, default: "2"}
- group:
    unless: $(var container)
    children:
    - node: &pick_place_milk
        pkg: pacts_ros
        respawn: "true"  # a node that dies comes back (the planner retries its step)
        respawn_delay: 1.0
        exec: skill_node
        name: pick_place_milk
        param:
        - {name: skill, value: pick_place_milk}
        - {name: checkpoint, value: $(var models)/pick_place_milk}
    - node: &pick_place_bread
        pkg: pacts_ros
        respawn: "true"
        respawn_delay: 1.0
        exec: skill_node
        name: pick_place_bread
        param:
        - {name: skill, value: pick_place_bread}
        - {name: checkpoint, value: $(var models)/pick_place_bread}
    - node: &pick_place_cereal
        pkg: pacts_ros
        respawn: "true"
        respawn_delay: 1.0
        exec: skill_node
        name: pick_place_cereal
        param:
        - {name: skill, value: pick_place_cereal}
        - {name: checkpoint, value: $(var models)/pick_place_cereal}
    - node: &pick_place_can
        pkg: pacts_ros
        respawn: "true"
        respawn_delay: 1.0
        exec: skill_node
        name: pick_place_can
        param:
        - {name: skill, value: pick_place_can}
        - {name: checkpoint, value: $(var models)/pick_place_can}
- node_container:
    if: $(var container)
    pkg: pacts_ros
    exec: component_container
    name: skill_container
    respawn: "true"  # a raising component ends its container: all its nodes reload
    respawn_delay: 1.0
    composable_node:
    - {<<: *pick_place_milk, plugin: SkillNode}
    - {<<: *pick_place_bread, plugin: SkillNode}
    - {<<: *pick_place_cereal, plugin: SkillNode}
    - {<<: *pick_place_can, plugin: SkillNode}
# The simulator, the lifecycle manager (bringing up node_names, the skills above, in that
# order) and the planner.
- include:
    file: $(dirname)/stack.launch.yaml
    arg:
    - {name: env, value: robosuite_pick_place}
    - {name: node_names, value: "[pick_place_milk, pick_place_bread, pick_place_cereal, pick_place_can]"}
    - {name: seed, value: $(var seed)}
    - {name: camera, value: $(var camera)}
    - {name: container, value: $(var container)}
    - {name: state_source, value: $(var state_source)}
    - {name: skill_timeout_s, value: $(var skill_timeout_s)}
    - {name: max_step_failures, value: $(var max_step_failures)}
    - {name: debounce, value: $(var debounce)}
    - {name: home_service, value: /sim_bridge/home}
    - {name: step_pause_s, value: "2.0"}
