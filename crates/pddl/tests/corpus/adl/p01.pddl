(define (problem get-paid)
  (:domain briefcase)
  (:objects home office - location
            dictionary paycheck - portable)
  (:init (at dictionary home) (at paycheck home) (is-at home) (in paycheck))
  (:goal (and (at dictionary office)
              (exists (?l - location) (and (at paycheck ?l) (not (in paycheck))))
              (forall (?x - portable) (imply (in ?x) (is-at office))))))
