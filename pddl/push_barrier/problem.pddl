; The PushBarrier scene: the T and the L start behind the closed barrier.
(define (problem align_both)
  (:domain push_barrier)
  (:objects t l - block)
  (:init)
  (:goal (and (aligned t) (aligned l))))
