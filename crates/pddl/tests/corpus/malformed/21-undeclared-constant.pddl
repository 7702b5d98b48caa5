; expect: error 8:20 constant `table` is not declared in this domain
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty) (holding ?x))
  (:action put-down
    :parameters (?x)
    :precondition (holding ?x)
    :effect (on ?x table)))
