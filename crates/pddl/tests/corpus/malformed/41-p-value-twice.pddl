; expect: error 7:10 `(fuel truck)` is given two initial values, 15 and 20
; domain: numeric/domain.pddl
(define (problem p)
  (:domain fuel-transport)
  (:objects truck - vehicle home - depot)
  (:init (at truck home) (= (fuel truck) 15) (= (capacity truck) 30)
         (= (fuel truck) 20))
  (:goal (at truck home)))
