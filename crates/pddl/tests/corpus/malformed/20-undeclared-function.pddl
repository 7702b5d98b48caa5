; expect: error 5:52 function `fuel-level` is not declared in this domain
(define (domain d)
  (:requirements :numeric-fluents)
  (:functions (fuel))
  (:action refuel :parameters () :precondition (< (fuel-level) 10) :effect (assign (fuel) 10)))
