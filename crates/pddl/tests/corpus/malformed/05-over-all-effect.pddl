; expect: error 9:32 `over all` cannot be used in an effect: effects happen `at start` or `at end`
(define (domain d)
  (:requirements :durative-actions)
  (:predicates (p) (q))
  (:durative-action a
    :parameters ()
    :duration (= ?duration 1)
    :condition (at start (p))
    :effect (and (at end (q)) (over all (not (p))))))
