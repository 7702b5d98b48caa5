; expect: error 2:10 this is a problem file, but a domain file was expected here: expected `(domain NAME)`
(define (problem p)
  (:domain d)
  (:init)
  (:goal (and)))
