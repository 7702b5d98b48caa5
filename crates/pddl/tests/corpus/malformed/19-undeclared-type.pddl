; expect: error 5:25 type `vehicle` is not declared in this domain
(define (domain d)
  (:requirements :typing)
  (:types truck place)
  (:predicates (at ?v - vehicle ?p - place))
  (:action a :parameters () :effect (and)))
