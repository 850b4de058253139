# The composed PushBarrier stack: simulator, five learned skills, the planner.
#   ros2 launch pacts_ros push_barrier.launch.yaml      (or: pacts-ros launch pacts_ros ...)
#   container:=true: skills in one component_container, simulator + planner in another (as in
#   cube_packing.launch.yaml)
launch:
- arg: {name: seed, default: "0"}
- arg: {name: camera, default: "true"}
- arg: {name: models, default: models/push_barrier}
- arg: {name: state_source, default: beliefs}
- arg: {name: container, default: "false"}
# The expert pushes a block through and aligns it in 25-40 s (250-400 steps at 10 Hz); a
# learned skill gets twice that.
- arg: {name: skill_timeout_s, default: "80.0"}
- arg: {name: max_step_failures, default: "2"}
# A fall must last 0.6 s: two transit readings (one per 8-step chunk), four align readings
# (one per 2 steps), whose beliefs about other atoms flicker (scripts/eval_belief_debounce.py).
- arg: {name: fall_hold_s, default: "0.6"}
- group:
    unless: $(var container)
    children:
    - node: &open_barrier
        pkg: pacts_ros
        respawn: "true"  # a node that dies comes back (the planner retries its step)
        respawn_delay: 1.0
        exec: skill_node
        name: open_barrier
        param:
        - {name: skill, value: open_barrier}
        - {name: checkpoint, value: $(var models)/open_barrier}
    - node: &push_through_t
        pkg: pacts_ros
        respawn: "true"
        respawn_delay: 1.0
        exec: skill_node
        name: push_through_t
        param:
        - {name: skill, value: push_through_t}
        - {name: checkpoint, value: $(var models)/push_through_t}
    - node: &push_through_l
        pkg: pacts_ros
        respawn: "true"
        respawn_delay: 1.0
        exec: skill_node
        name: push_through_l
        param:
        - {name: skill, value: push_through_l}
        - {name: checkpoint, value: $(var models)/push_through_l}
    - node: &align_t
        pkg: pacts_ros
        respawn: "true"
        respawn_delay: 1.0
        exec: skill_node
        name: align_t
        param:
        - {name: skill, value: align_t}
        - {name: checkpoint, value: $(var models)/align_t}
        - {name: execute_steps, value: 2}  # as evaluated: it re-decides every 2 steps
        - {name: sample_ahead_steps, value: 1}  # below execute_steps
        - {name: belief_samples, value: 8}  # averaged beliefs: fewer false stops (docs/ros.md)
    - node: &align_l
        pkg: pacts_ros
        respawn: "true"
        respawn_delay: 1.0
        exec: skill_node
        name: align_l
        param:
        - {name: skill, value: align_l}
        - {name: checkpoint, value: $(var models)/align_l}
        - {name: execute_steps, value: 2}
        - {name: sample_ahead_steps, value: 1}
        - {name: belief_samples, value: 8}
- node_container:
    if: $(var container)
    pkg: pacts_ros
    exec: component_container
    name: skill_container
    respawn: "true"  # a raising component ends its container: all its nodes reload
    respawn_delay: 1.0
    composable_node:
    - {<<: *open_barrier, plugin: SkillNode}
    - {<<: *push_through_t, plugin: SkillNode}
    - {<<: *push_through_l, plugin: SkillNode}
    - {<<: *align_t, plugin: SkillNode}
    - {<<: *align_l, plugin: SkillNode}
# The simulator, the lifecycle manager (bringing up node_names, the skills above, in that
# order) and the planner.
- include:
    file: $(dirname)/stack.launch.yaml
    arg:
    - {name: env, value: push_barrier}
    - {name: node_names, value: "[open_barrier, push_through_t, push_through_l, align_t, align_l]"}
    - {name: seed, value: $(var seed)}
    - {name: camera, value: $(var camera)}
    - {name: container, value: $(var container)}
    - {name: state_source, value: $(var state_source)}
    - {name: skill_timeout_s, value: $(var skill_timeout_s)}
    - {name: max_step_failures, value: $(var max_step_failures)}
    - {name: fall_hold_s, value: $(var fall_hold_s)}
