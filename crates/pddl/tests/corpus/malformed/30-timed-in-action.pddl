; expect: error 4:43 `at start` can only be used in a `:durative-action` (`a` is an `:action`)
(define (domain d)
  (:predicates (p))
  (:action a :parameters () :precondition (at start (p)) :effect (not (p))))
