; A 12-cube variant of the cube-packing scene, for planner benchmarks only (no simulator has it).
(define (problem pack_all_12)
  (:domain cube_packing)
  (:objects red green blue yellow orange purple cyan magenta white black brown pink - cube)
  (:init (gripper_empty))
  (:goal (and (packed red) (packed green) (packed blue) (packed yellow)
              (packed orange) (packed purple) (packed cyan) (packed magenta)
              (packed white) (packed black) (packed brown) (packed pink))))
