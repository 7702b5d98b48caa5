; expect: error 5:26 `-` at the end of the list must be followed by a type
(define (domain d)
  (:requirements :typing)
  (:types block)
  (:predicates (on ?x ?y -))
  (:action a :parameters () :effect (and)))
