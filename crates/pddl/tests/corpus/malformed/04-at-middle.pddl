; expect: error 8:17 `at middle` is not a time specifier: expected `at start`, `at end` or `over all`
(define (domain d)
  (:requirements :durative-actions)
  (:predicates (p) (q))
  (:durative-action a
    :parameters ()
    :duration (= ?duration 1)
    :condition (at middle (p))
    :effect (at end (q))))
