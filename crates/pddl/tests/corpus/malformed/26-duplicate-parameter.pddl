; expect: error 6:21 parameter `?X` is declared twice in action `stack`
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty) (holding ?x))
  (:action stack
    :parameters (?x ?X)
    :precondition (holding ?x)
    :effect (clear ?x)))
