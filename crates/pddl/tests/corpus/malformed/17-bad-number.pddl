; expect: error 5:59 `1e3` is not a number: PDDL numbers are written like `10`, `-2` or `0.5`
(define (domain d)
  (:requirements :numeric-fluents)
  (:functions (fuel))
  (:action refuel :parameters () :effect (increase (fuel) 1e3)))
