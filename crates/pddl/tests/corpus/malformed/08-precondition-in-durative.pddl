; expect: error 8:5 `:precondition` is not a part of a `:durative-action`
(define (domain d)
  (:requirements :durative-actions)
  (:predicates (p) (q))
  (:durative-action a
    :parameters ()
    :duration (= ?duration 1)
    :precondition (at start (p))
    :effect (at end (q))))
