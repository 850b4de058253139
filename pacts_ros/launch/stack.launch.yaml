# What every composed stack runs besides its skills: the simulator, the lifecycle manager and the
# planner, as separate processes or (container:=true) as components of stack_container.
# Included by cube_packing, push_barrier and robosuite_pick_place.launch.yaml, which launch the
# skills and pass their names as node_names (the manager brings them up in that order).
# The domain, problem and skills file are pddl/<env>/{domain,problem}.pddl and
# config/<env>_skills.yaml unless given.
launch:
- arg: {name: env}
- arg: {name: node_names}  # a YAML list, e.g. "[pack_red, pack_green]"
- arg: {name: seed}
- arg: {name: camera}
- arg: {name: container}
- arg: {name: state_source}
- arg: {name: skill_timeout_s}
- arg: {name: max_step_failures}
- arg: {name: domain, default: pddl/$(var env)/domain.pddl}
- arg: {name: problem, default: pddl/$(var env)/problem.pddl}
- arg: {name: skills, default: config/$(var env)_skills.yaml}
# The planner's own defaults: no going home between steps, 2 readings to take a belief.
- arg: {name: home_service, default: ""}
- arg: {name: step_pause_s, default: "0.0"}
- arg: {name: debounce, default: "2"}
- arg: {name: fall_hold_s, default: "0.0"}
- group:
    unless: $(var container)
    children:
    - node: &sim_bridge
        pkg: pacts_ros
        exec: sim_bridge_node
        name: sim_bridge
        param:
        - {name: env, value: $(var env)}
        - {name: seed, value: $(var seed)}
        - {name: camera, value: $(var camera)}
    - node: &lifecycle_manager
        pkg: pacts_ros
        exec: lifecycle_manager
        name: lifecycle_manager
        param:
        - {name: node_names, value: $(var node_names)}
    - node: &planner
        pkg: pacts_ros
        respawn: "true"
        respawn_delay: 1.0
        exec: planner_node
        name: planner
        param:
        - {name: domain, value: $(var domain)}
        - {name: problem, value: $(var problem)}
        - {name: skills, value: $(var skills)}
        - {name: state_source, value: $(var state_source)}
        - {name: skill_timeout_s, value: $(var skill_timeout_s)}
        - {name: max_step_failures, value: $(var max_step_failures)}
        - {name: debounce, value: $(var debounce)}
        - {name: fall_hold_s, value: $(var fall_hold_s)}
        # quoted: launch reads a substituted value as YAML, where an empty one is null
        - {name: home_service, value: "'$(var home_service)'"}
        - {name: step_pause_s, value: $(var step_pause_s)}
# The same nodes, with the same names and parameters, as components of one process (MuJoCo or
# pymunk, unified-planning), which starts beside the skills' container.
- node_container:
    if: $(var container)
    pkg: pacts_ros
    exec: component_container
    name: stack_container
    respawn: "true"  # a raising component ends its container: all its nodes reload
    respawn_delay: 1.0
    composable_node:
    - {<<: *sim_bridge, plugin: SimBridgeNode}
    - {<<: *planner, plugin: PlannerNode}
    - {<<: *lifecycle_manager, plugin: LifecycleManager}
