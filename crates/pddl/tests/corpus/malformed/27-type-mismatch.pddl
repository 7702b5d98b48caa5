; expect: error 9:20 argument 2 of `at` must be of type `place`, but `?t` is of type `truck`
(define (domain d)
  (:requirements :typing)
  (:types truck place)
  (:predicates (at ?v - truck ?p - place))
  (:action park
    :parameters (?t - truck ?p - place)
    :precondition (at ?t ?p)
    :effect (at ?t ?t)))
