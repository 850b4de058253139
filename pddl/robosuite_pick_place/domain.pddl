; robosuite PickPlace: one skill per object, pick_place_<object> = (pick_place <object>).
; The effects are what a pick_place skill's beliefs show when it ends: the object is in its
; bin and the gripper has let go of it. (grasped ?o) is true only while a skill runs.
(define (domain robosuite_pick_place)
  (:requirements :strips :typing :negative-preconditions)
  (:types object)
  (:predicates
    (grasped ?o - object)
    (in_bin ?o - object)
    (gripper_empty))

  (:action pick_place
    :parameters (?o - object)
    :precondition (and (gripper_empty) (not (in_bin ?o)))
    :effect (and (in_bin ?o) (gripper_empty) (not (grasped ?o)))))
