; expect: warning 7:19 `or` needs the requirement `:disjunctive-preconditions`, which this domain does not declare
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty) (holding ?x))
  (:action pick-up
    :parameters (?x)
    :precondition (or (clear ?x) (ontable ?x))
    :effect (holding ?x)))
