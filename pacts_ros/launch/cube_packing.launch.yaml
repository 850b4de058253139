# The composed cube-packing stack: simulator, four learned pack skills, the planner.
#   ros2 launch pacts_ros cube_packing.launch.yaml      (or: pacts-ros launch pacts_ros ...)
#   pacts-ros launch pacts_ros cube_packing.launch.yaml container:=true   (all in one process)
# container:=true runs the nodes as components of pacts_ros' component_container (two processes
# instead of six: torch is imported once); ros2 launch on an apt install cannot load Python
# components into it (no composition_interfaces service), so it is off by default.
launch:
- arg: {name: seed, default: "0"}
- arg: {name: camera, default: "true"}
- arg: {name: models, default: models/cube_packing}
- arg: {name: state_source, default: beliefs}
- arg: {name: container, default: "false"}
# A pack takes 2.5-3.5 s (50-70 control steps) on a free CPU; 15 s leaves room for regrasps
# and for a loaded machine. After every step the arm goes home (1.5 s), where the skills
# start most reliably; a skill that failed is retried from the rolled-back state.
- arg: {name: skill_timeout_s, default: "15.0"}
- arg: {name: max_step_failures, default: "3"}
- group:
    unless: $(var container)
    children:
    - node: &pack_red
        pkg: pacts_ros
        respawn: "true"  # a node that dies comes back (the planner retries its step)
        respawn_delay: 1.0
        exec: skill_node
        name: pack_red
        param:
        - {name: skill, value: pack_red}
        - {name: checkpoint, value: $(var models)/pack_red}
    - node: &pack_green
        pkg: pacts_ros
        respawn: "true"
        respawn_delay: 1.0
        exec: skill_node
        name: pack_green
        param:
        - {name: skill, value: pack_green}
        - {name: checkpoint, value: $(var models)/pack_green}
    - node: &pack_blue
        pkg: pacts_ros
        respawn: "true"
        respawn_delay: 1.0
        exec: skill_node
        name: pack_blue
        param:
        - {name: skill, value: pack_blue}
        - {name: checkpoint, value: $(var models)/pack_blue}
    - node: &pack_yellow
        pkg: pacts_ros
        respawn: "true"
        respawn_delay: 1.0
        exec: skill_node
        name: pack_yellow
        param:
        - {name: skill, value: pack_yellow}
        - {name: checkpoint, value: $(var models)/pack_yellow}
# The same skills, with the same names and parameters, as components of one process (torch);
# simulator and planner (MuJoCo, unified-planning) go into stack.launch.yaml's stack_container,
# so the two start on both cores at once.
- node_container:
    if: $(var container)
    pkg: pacts_ros
    exec: component_container
    name: skill_container
    respawn: "true"  # a raising component ends its container: all its nodes reload
    respawn_delay: 1.0
    composable_node:
    - {<<: *pack_red, plugin: SkillNode}
    - {<<: *pack_green, plugin: SkillNode}
    - {<<: *pack_blue, plugin: SkillNode}
    - {<<: *pack_yellow, plugin: SkillNode}
# The simulator, the lifecycle manager (bringing up node_names, the skills above, in that
# order) and the planner.
- include:
    file: $(dirname)/stack.launch.yaml
    arg:
    - {name: env, value: cube_packing}
    - {name: node_names, value: "[pack_red, pack_green, pack_blue, pack_yellow]"}
    - {name: seed, value: $(var seed)}
    - {name: camera, value: $(var camera)}
    - {name: container, value: $(var container)}
    - {name: state_source, value: $(var state_source)}
    - {name: skill_timeout_s, value: $(var skill_timeout_s)}
    - {name: max_step_failures, value: $(var max_step_failures)}
    - {name: home_service, value: /sim_bridge/home}
    - {name: step_pause_s, value: "2.0"}
