; expect: error 3:1 the problem has no `(:goal ...)`
; domain: blocks/domain.pddl
(define (problem p)
  (:domain blocks)
  (:objects a)
  (:init (clear a)))
