; expect: error 5:17 object `A` is declared twice
; domain: blocks/domain.pddl
(define (problem p)
  (:domain blocks)
  (:objects a b A)
  (:init (clear a))
  (:goal (clear a)))
