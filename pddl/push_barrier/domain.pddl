; Push barrier: skills open_barrier = (open_barrier), align_t = (align t), align_l = (align l).
; (align ?b) pushes a block through the open barrier onto its goal pose, so both (through ?b)
; and (aligned ?b) hold when the skill ends.
(define (domain push_barrier)
  (:requirements :strips :typing :negative-preconditions)
  (:types block)
  (:predicates
    (barrier_open)
    (through ?b - block)
    (aligned ?b - block))

  (:action open_barrier
    :parameters ()
    :precondition (not (barrier_open))
    :effect (barrier_open))

  (:action align
    :parameters (?b - block)
    :precondition (barrier_open)
    :effect (and (through ?b) (aligned ?b))))
