; expect: error 6:3 unclosed parenthesis: the `(` of `(:init` is never closed
; domain: blocks/domain.pddl
(define (problem p)
  (:domain blocks)
  (:objects a b)
  (:init (clear a) (ontable a)
  (:goal (clear a)))
