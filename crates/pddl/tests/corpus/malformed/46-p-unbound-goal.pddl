; expect: error 7:16 variable `?b` is not bound here: a goal can only use variables introduced by `forall` or `exists`
; domain: blocks/domain.pddl
(define (problem p)
  (:domain blocks)
  (:objects a b)
  (:init (clear a))
  (:goal (on a ?b)))
