; expect: error 5:52 `increase` updates a function: write `(increase (f ...) value)` or, for a function without arguments, `(increase f value)`; found `10`
(define (domain d)
  (:requirements :numeric-fluents)
  (:functions (fuel))
  (:action refuel :parameters () :effect (increase 10 fuel)))
