; expect: warning 7:10 `(on b a)` is listed twice in `:init`
; domain: blocks/domain.pddl
(define (problem p)
  (:domain blocks)
  (:objects a b)
  (:init (clear b) (on b a) (ontable a)
         (on b a) (handempty))
  (:goal (on a b)))
