; expect: error 7:35 `not` takes exactly one condition, found 2
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty) (holding ?x))
  (:action pick-up
    :parameters (?x)
    :precondition (and (clear ?x) (not (ontable ?x) (holding ?x)))
    :effect (holding ?x)))
