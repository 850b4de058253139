; robosuite Stack: one skill, stack = (stack cube_a cube_b), for the single-policy table.
(define (domain robosuite_stack)
  (:requirements :strips :typing :negative-preconditions)
  (:types cube)
  (:predicates
    (grasped ?c - cube)
    (on ?a - cube ?b - cube)
    (gripper_empty))

  (:action stack
    :parameters (?a - cube ?b - cube)
    :precondition (and (gripper_empty) (not (on ?a ?b)))
    :effect (and (on ?a ?b) (gripper_empty) (not (grasped ?a)))))
