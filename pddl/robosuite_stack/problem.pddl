; The Stack scene: cube_a (4 cm) and cube_b (5 cm) on the table, the arm at home.
(define (problem stack_a_on_b)
  (:domain robosuite_stack)
  (:objects cube_a cube_b - cube)
  (:init (gripper_empty))
  (:goal (on cube_a cube_b)))
