; expect: error 6:3 action `b` is not closed before `(:action c` starts: a `)` is probably missing
; balanced overall, but action `c` ends up inside `b`
(define (domain d)
  (:predicates (p) (q))
  (:action a :parameters () :effect (p))
  (:action b :parameters () :effect (q)
  (:action c :parameters () :effect (not (p))))
)
