; expect: error 4:11 type `a` is its own ancestor: the `:types` hierarchy has a cycle
(define (domain d)
  (:requirements :typing)
  (:types a - b
          b - a)
  (:predicates (p ?x - a))
  (:action act :parameters () :effect (and)))
