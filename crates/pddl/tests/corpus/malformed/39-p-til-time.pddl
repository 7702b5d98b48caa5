; expect: error 6:25 a timed initial literal is written `(at TIME (p ...))`; `soon` is not a number
; domain: temporal/domain.pddl
(define (problem p)
  (:domain battery-delivery)
  (:objects bot - robot x - place)
  (:init (at bot x) (at soon (shop-open)))
  (:goal (shop-open)))
