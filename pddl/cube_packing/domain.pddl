; Cube packing: one skill per cube, pack_<color> = (pack <color>).
; The effects are exactly what a pack skill's beliefs show when it ends: the cube is in the
; container, the gripper has let go of it and is empty. (holding ?c) is true only while a
; skill runs; no action needs it, but the oracle and the learned beliefs report it.
(define (domain cube_packing)
  (:requirements :strips :typing :negative-preconditions)
  (:types cube)
  (:predicates
    (holding ?c - cube)
    (packed ?c - cube)
    (gripper_empty))

  (:action pack
    :parameters (?c - cube)
    :precondition (and (gripper_empty) (not (packed ?c)))
    :effect (and (packed ?c) (gripper_empty) (not (holding ?c)))))
