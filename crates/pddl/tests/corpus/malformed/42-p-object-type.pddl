; expect: error 6:14 argument 1 of `at` must be of type `physobj`, but `pos1` is of type `location`
; domain: logistics/domain.pddl
(define (problem p)
  (:domain logistics)
  (:objects apt1 - airport pos1 - location cit1 - city)
  (:init (at pos1 apt1) (in-city pos1 cit1))
  (:goal (in-city apt1 cit1)))
