; The PickPlace scene: milk, bread, cereal and can start in the left bin, the arm at home.
(define (problem pick_place_all)
  (:domain robosuite_pick_place)
  (:objects milk bread cereal can - object)
  (:init (gripper_empty))
  (:goal (and (in_bin milk) (in_bin bread) (in_bin cereal) (in_bin can))))
