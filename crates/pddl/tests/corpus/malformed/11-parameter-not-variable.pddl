; expect: error 6:18 expected parameters, found `x`: variables start with `?`
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty) (holding ?x))
  (:action pick-up
    :parameters (x)
    :precondition (clear ?x)
    :effect (holding ?x)))
