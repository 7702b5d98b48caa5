; expect: error 6:20 `:init` lists only true facts: leave out `(not ...)`, everything not listed is false
; domain: blocks/domain.pddl
(define (problem p)
  (:domain blocks)
  (:objects a)
  (:init (clear a) (not (handempty)))
  (:goal (clear a)))
