; expect: error 6:38 object `c10` is not declared in this problem or as a constant of its domain
; domain: blocks/domain.pddl
(define (problem p)
  (:domain blocks)
  (:objects a b c)
  (:init (clear a) (ontable a) (on b c10) (handempty))
  (:goal (on a b)))
