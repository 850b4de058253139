; Push barrier: skills open_barrier = (open_barrier), push_through_t = (push_through t),
; push_through_l = (push_through l), align_t = (align t), align_l = (align l).
; (push_through ?b) pushes a block from the start side through the open barrier; (align ?b)
; pushes a block that is through onto its goal pose, whether or not the barrier is still open.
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

  (:action push_through
    :parameters (?b - block)
    :precondition (and (barrier_open) (not (through ?b)))
    :effect (through ?b))

  (:action align
    :parameters (?b - block)
    :precondition (through ?b)
    :effect (aligned ?b)))
