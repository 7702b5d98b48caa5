; expect: error 6:27 predicate `fuel` is not declared in this domain
; domain: numeric/domain.pddl
(define (problem p)
  (:domain fuel-transport)
  (:objects truck - vehicle home - depot)
  (:init (at truck home) (fuel truck))
  (:goal (at truck home)))
