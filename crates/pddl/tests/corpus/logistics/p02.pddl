;; One city, one truck: the smallest logistics task.
(define (problem logistics-1-1)
  (:domain logistics)
  (:objects t - truck a b - location c - city p - package)
  (:init (at t a) (at p a) (in-city a c) (in-city b c))
  (:goal (at p b)))
