; expect: error 8:36 in a durative action every condition needs a time specifier: write `(at start ...)`, `(at end ...)` or `(over all ...)`
(define (domain d)
  (:requirements :durative-actions)
  (:predicates (p) (q))
  (:durative-action a
    :parameters ()
    :duration (= ?duration 1)
    :condition (and (at start (p)) (q))
    :effect (at end (not (p)))))
