; expect: error 6:12 action `pick-up` is defined twice
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty) (holding ?x))
  (:action pick-up :parameters (?x) :precondition (clear ?x) :effect (holding ?x))
  (:action pick-up :parameters (?x) :precondition (ontable ?x) :effect (holding ?x)))
