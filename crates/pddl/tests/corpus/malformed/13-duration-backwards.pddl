; expect: error 7:18 a duration constraint compares `?duration`, found `10`: write `(= ?duration value)`
(define (domain d)
  (:requirements :durative-actions)
  (:predicates (p))
  (:durative-action a
    :parameters ()
    :duration (= 10 ?duration)
    :condition (at start (p))
    :effect (at end (not (p)))))
