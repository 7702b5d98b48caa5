; expect: error 3:26 `:time-travel` is not a PDDL requirement
(define (domain d)
  (:requirements :strips :time-travel)
  (:predicates (p))
  (:action a :parameters () :effect (p)))
