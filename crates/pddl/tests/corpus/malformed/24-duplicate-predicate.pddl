; expect: error 4:39 predicate `CLEAR` is declared twice
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (clear ?x) (CLEAR ?y))
  (:action a :parameters () :effect (and)))
