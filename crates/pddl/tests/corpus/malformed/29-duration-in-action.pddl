; expect: error 5:58 `?duration` can only be used inside a durative action
(define (domain d)
  (:requirements :numeric-fluents)
  (:functions (clock))
  (:action tick :parameters () :effect (increase (clock) ?duration)))
