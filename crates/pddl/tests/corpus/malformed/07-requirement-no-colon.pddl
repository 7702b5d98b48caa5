; expect: error 3:26 requirements start with a colon: write `:typing`
(define (domain d)
  (:requirements :strips typing)
  (:predicates (p))
  (:action a :parameters () :effect (p)))
