; expect: error 3:1 unclosed parenthesis: the `(` of `(define` is never closed
; the file ends before the `(define` is closed
(define (domain d)
  (:predicates (p))
  (:action a :parameters () :effect (p))
