; expect: error 5:52 `increase` updates a function: write `(increase (f ...) value)`, found `fuel`
(define (domain d)
  (:requirements :numeric-fluents)
  (:functions (fuel))
  (:action refuel :parameters () :effect (increase fuel 10)))
