; expect: error 8:12 `minimise` is not a metric direction: expected `minimize` or `maximize`
; domain: numeric/domain.pddl
(define (problem p)
  (:domain fuel-transport)
  (:objects truck - vehicle home - depot)
  (:init (at truck home) (= (fuel-bought) 0))
  (:goal (at truck home))
  (:metric minimise (fuel-bought)))
