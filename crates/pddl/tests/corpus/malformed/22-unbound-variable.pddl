; expect: error 7:44 variable `?y` is not bound here: it is neither a parameter of action `stack` nor introduced by an enclosing `forall` or `exists`
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty) (holding ?x))
  (:action stack
    :parameters (?x)
    :precondition (and (holding ?x) (clear ?y))
    :effect (on ?x ?y)))
