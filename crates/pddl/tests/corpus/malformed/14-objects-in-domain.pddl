; expect: error 4:4 `:objects` is not a domain section
(define (domain d)
  (:predicates (p ?x))
  (:objects a b)
  (:action a :parameters (?x) :effect (p ?x)))
