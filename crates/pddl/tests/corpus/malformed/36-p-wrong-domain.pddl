; expect: error 4:12 this problem is for domain `blockz`, but the domain given is `blocks`
; domain: blocks/domain.pddl
(define (problem p)
  (:domain blockz)
  (:objects a)
  (:init (clear a))
  (:goal (clear a)))
