; expect: warning 5:21 the durative action `a` needs the requirement `:durative-actions`, which this domain does not declare
(define (domain d)
  (:requirements :strips)
  (:predicates (p))
  (:durative-action a
    :parameters ()
    :duration (= ?duration 1)
    :condition (at start (p))
    :effect (at end (not (p)))))
