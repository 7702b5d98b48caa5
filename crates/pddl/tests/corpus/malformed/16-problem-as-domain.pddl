; expect: error 2:10 this is a problem file, but a domain was expected: expected `(domain NAME)`
(define (problem p)
  (:domain d)
  (:init)
  (:goal (and)))
