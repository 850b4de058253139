# The composed cube-packing stack: simulator, four learned pack skills, the planner.
#   ros2 launch pacts_ros cube_packing.launch.yaml      (or: pacts-ros launch pacts_ros ...)
launch:
- arg: {name: seed, default: "0"}
- arg: {name: camera, default: "true"}
- arg: {name: models, default: models/cube_packing}
- arg: {name: state_source, default: beliefs}
# A pack takes 2.5-3.5 s (50-70 control steps) on a free CPU; 15 s leaves room for regrasps
# and for a loaded machine. After every step the arm goes home (1.5 s), where the skills
# start most reliably; a skill that failed is retried from the rolled-back state.
- arg: {name: skill_timeout_s, default: "15.0"}
- arg: {name: max_step_failures, default: "3"}
- node:
    pkg: sim_bridge
    exec: sim_bridge_node
    name: sim_bridge
    param:
    - {name: env, value: cube_packing}
    - {name: seed, value: $(var seed)}
    - {name: camera, value: $(var camera)}
- node:
    pkg: pacts_ros
    exec: skill_node
    name: pack_red
    param:
    - {name: skill, value: pack_red}
    - {name: checkpoint, value: $(var models)/pack_red}
- node:
    pkg: pacts_ros
    exec: skill_node
    name: pack_green
    param:
    - {name: skill, value: pack_green}
    - {name: checkpoint, value: $(var models)/pack_green}
- node:
    pkg: pacts_ros
    exec: skill_node
    name: pack_blue
    param:
    - {name: skill, value: pack_blue}
    - {name: checkpoint, value: $(var models)/pack_blue}
- node:
    pkg: pacts_ros
    exec: skill_node
    name: pack_yellow
    param:
    - {name: skill, value: pack_yellow}
    - {name: checkpoint, value: $(var models)/pack_yellow}
- node:
    pkg: pacts_ros
    exec: planner_node
    name: planner
    param:
    - {name: domain, value: pddl/cube_packing/domain.pddl}
    - {name: problem, value: pddl/cube_packing/problem.pddl}
    - {name: skills, value: config/cube_packing_skills.yaml}
    - {name: state_source, value: $(var state_source)}
    - {name: skill_timeout_s, value: $(var skill_timeout_s)}
    - {name: max_step_failures, value: $(var max_step_failures)}
    - {name: home_service, value: /sim_bridge/home}
    - {name: step_pause_s, value: 2.0}
