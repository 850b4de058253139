; The four-cube scene of the CubePacking simulator: all cubes start in their start regions.
(define (problem pack_all)
  (:domain cube_packing)
  (:objects red green blue yellow - cube)
  (:init (gripper_empty))
  (:goal (and (packed red) (packed green) (packed blue) (packed yellow))))
